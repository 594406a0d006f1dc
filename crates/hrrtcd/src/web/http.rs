//! The gateway's HTTP side: a request head read within limits (size, time),
//! then either a file of the page or the upgrade to a WebSocket. One request
//! per connection; anything else is answered with its status code and
//! counted as refused.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;

use super::{assets, session, Counters, Hub, MAX_CLIENTS, MAX_CONNECTIONS};
use crate::shared::Shared;

/// The largest request head (request line and headers).
const MAX_HEAD: usize = 8 * 1024;
/// How long a client has to send its request head.
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);
/// How often the accept loop looks at the daemon's stop flag.
const STOP_POLL: Duration = Duration::from_millis(100);

pub async fn serve(listener: std::net::TcpListener, hub: Arc<Hub>, shared: Arc<Shared>) {
    let listener = match TcpListener::from_std(listener) {
        Ok(l) => l,
        Err(e) => {
            tracing::error!("web: cannot listen: {e}");
            return;
        }
    };
    let slots = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let mut next_id = 0u64;
    while !shared.stopping() {
        let accepted = tokio::select! {
            a = listener.accept() => a,
            () = tokio::time::sleep(STOP_POLL) => continue,
        };
        let Ok((stream, _peer)) = accepted else {
            continue;
        };
        let Ok(slot) = slots.clone().try_acquire_owned() else {
            Counters::add(&hub.counters.refused);
            drop(stream);
            continue;
        };
        next_id += 1;
        let (hub, id) = (hub.clone(), next_id);
        tokio::spawn(async move {
            connection(stream, hub, id).await;
            drop(slot);
        });
    }
}

/// A parsed request head.
struct Head {
    method: String,
    path: String,
    /// Header names in lower case.
    headers: HashMap<String, String>,
}

impl Head {
    fn header(&self, name: &str) -> Option<&str> {
        self.headers.get(name).map(String::as_str)
    }

    fn has_token(&self, name: &str, token: &str) -> bool {
        self.header(name)
            .is_some_and(|v| v.split(',').any(|t| t.trim().eq_ignore_ascii_case(token)))
    }
}

/// Reads up to the end of the head; returns it and what came after it.
async fn read_head(stream: &mut TcpStream) -> Option<(Head, Vec<u8>)> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    let end = loop {
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i;
        }
        if buf.len() > MAX_HEAD {
            return None;
        }
        let n = stream.read(&mut chunk).await.ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
    };
    let text = std::str::from_utf8(&buf[..end]).ok()?;
    let mut lines = text.split("\r\n");
    let mut request = lines.next()?.split(' ');
    let (method, path, version) = (request.next()?, request.next()?, request.next()?);
    if !version.starts_with("HTTP/1.") || request.next().is_some() {
        return None;
    }
    let mut headers = HashMap::new();
    for line in lines {
        let (name, value) = line.split_once(':')?;
        headers.insert(name.trim().to_ascii_lowercase(), value.trim().to_string());
    }
    let rest = buf[end + 4..].to_vec();
    Some((
        Head {
            method: method.to_string(),
            path: path.to_string(),
            headers,
        },
        rest,
    ))
}

async fn respond(stream: &mut TcpStream, status: &str, content_type: &str, body: &[u8]) {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(head.as_bytes()).await;
    let _ = stream.write_all(body).await;
    let _ = stream.shutdown().await;
}

async fn refuse(stream: &mut TcpStream, counters: &Counters, status: &str, why: &str) {
    Counters::add(&counters.refused);
    respond(stream, status, "text/plain; charset=utf-8", why.as_bytes()).await;
}

async fn connection(mut stream: TcpStream, hub: Arc<Hub>, id: u64) {
    let _ = stream.set_nodelay(true);
    let Ok(head) = tokio::time::timeout(HEAD_TIMEOUT, read_head(&mut stream)).await else {
        Counters::add(&hub.counters.refused);
        return;
    };
    let Some((head, rest)) = head else {
        return refuse(
            &mut stream,
            &hub.counters,
            "400 Bad Request",
            "not an HTTP request\n",
        )
        .await;
    };
    if head.method != "GET" {
        return refuse(
            &mut stream,
            &hub.counters,
            "405 Method Not Allowed",
            "GET only\n",
        )
        .await;
    }
    if head.path == "/ws" {
        return upgrade(stream, head, rest, hub, id).await;
    }
    match assets::lookup(&head.path, &hub.three) {
        Some((content_type, body)) => respond(&mut stream, "200 OK", content_type, &body).await,
        None => {
            let why = if head.path.starts_with("/three/") {
                "three.js is not installed where the daemon looks: apt install libjs-three, or npm install three and pass --web-three\n"
            } else {
                "no such file\n"
            };
            refuse(&mut stream, &hub.counters, "404 Not Found", why).await
        }
    }
}

/// The WebSocket handshake (RFC 6455 section 4.2), for pages of this
/// origin only: another site's page in the same browser may not drive the
/// daemon.
async fn upgrade(mut stream: TcpStream, head: Head, rest: Vec<u8>, hub: Arc<Hub>, id: u64) {
    let key = head.header("sec-websocket-key");
    let websocket = head.has_token("connection", "upgrade")
        && head.has_token("upgrade", "websocket")
        && head.header("sec-websocket-version") == Some("13");
    let (Some(key), true) = (key, websocket) else {
        return refuse(
            &mut stream,
            &hub.counters,
            "400 Bad Request",
            "not a WebSocket upgrade\n",
        )
        .await;
    };
    if let Some(origin) = head.header("origin") {
        let host = head.header("host").unwrap_or("");
        let own = ["http://", "https://"]
            .iter()
            .any(|scheme| origin.strip_prefix(scheme) == Some(host));
        if !own {
            return refuse(
                &mut stream,
                &hub.counters,
                "403 Forbidden",
                "a page of another origin\n",
            )
            .await;
        }
    }
    if crate::latest::lock(&hub.mailboxes).len() >= MAX_CLIENTS {
        return refuse(
            &mut stream,
            &hub.counters,
            "503 Service Unavailable",
            "too many clients\n",
        )
        .await;
    }
    let accept = tokio_tungstenite::tungstenite::handshake::derive_accept_key(key.as_bytes());
    let response = format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {accept}\r\n\r\n"
    );
    if stream.write_all(response.as_bytes()).await.is_err() {
        return;
    }
    session::run(stream, rest, hub, id).await;
}
