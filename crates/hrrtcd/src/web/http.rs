//! The gateway's HTTP side: a request head read within limits (size, time),
//! then either a file of the page or the upgrade to a WebSocket. One request
//! per connection; anything else is answered with its status code and
//! counted as refused.

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Semaphore;

use super::{assets, session, Counters, Hub, MAX_CONNECTIONS, SEND_TIMEOUT};
use crate::shutdown::Shutdown;

/// The largest request head (request line and headers).
const MAX_HEAD: usize = 8 * 1024;
/// How long a client has to send its request head.
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);
/// The pause after a failed accept.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

pub async fn serve(listener: std::net::TcpListener, hub: Arc<Hub>, mut shutdown: Shutdown) {
    let listener = match TcpListener::from_std(listener) {
        Ok(l) => l,
        Err(e) => {
            tracing::error!("web: cannot listen: {e}");
            return;
        }
    };
    let slots = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let mut next_id = 0u64;
    loop {
        let accepted = tokio::select! {
            a = listener.accept() => a,
            () = shutdown.recv() => break,
        };
        let Ok((stream, _peer)) = accepted else {
            // Out of file descriptors, say: try again a little later.
            tokio::time::sleep(ACCEPT_BACKOFF).await;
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

/// What a connection sent instead of a request head.
enum NoHead {
    /// Nothing: a browser's preconnect, a port scan. Not counted.
    Nothing,
    /// Something that is not a head within the limits.
    Bad,
}

/// Reads up to the end of the head; returns it and what came after it.
async fn read_head(stream: &mut TcpStream) -> Result<(Head, Vec<u8>), NoHead> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    let end = loop {
        let n = stream.read(&mut chunk).await.map_err(|_| NoHead::Bad)?;
        if n == 0 {
            return Err(if buf.is_empty() {
                NoHead::Nothing
            } else {
                NoHead::Bad
            });
        }
        buf.extend_from_slice(&chunk[..n]);
        match buf.windows(4).position(|w| w == b"\r\n\r\n") {
            Some(i) if i + 4 <= MAX_HEAD => break i,
            Some(_) => return Err(NoHead::Bad),
            None if buf.len() >= MAX_HEAD => return Err(NoHead::Bad),
            None => {}
        }
    };
    parse_head(&buf, end).ok_or(NoHead::Bad)
}

fn parse_head(buf: &[u8], end: usize) -> Option<(Head, Vec<u8>)> {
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

/// Sends a response and closes; a client that does not take it within
/// [`SEND_TIMEOUT`] loses it, and its connection slot is free again.
async fn respond(stream: &mut TcpStream, status: &str, content_type: &str, body: &[u8]) {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let send = async {
        stream.write_all(head.as_bytes()).await?;
        stream.write_all(body).await?;
        stream.shutdown().await
    };
    let _ = tokio::time::timeout(SEND_TIMEOUT, send).await;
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
    let (head, rest) = match head {
        Ok(h) => h,
        Err(NoHead::Nothing) => return,
        Err(NoHead::Bad) => {
            let why = "not an HTTP request within the limits\n";
            return refuse(&mut stream, &hub.counters, "400 Bad Request", why).await;
        }
    };
    if head.method != "GET" {
        let why = "GET only\n";
        return refuse(&mut stream, &hub.counters, "405 Method Not Allowed", why).await;
    }
    let (path, query) = head.path.split_once('?').unwrap_or((&head.path, ""));
    if path == "/ws" {
        // `?streams=none`: a client that only sends (the page's device
        // worker) gets its replies and no stream.
        let streams = query != "streams=none";
        return upgrade(stream, head, rest, hub, id, streams).await;
    }
    match assets::lookup(path, &hub.three) {
        Some((content_type, body)) => respond(&mut stream, "200 OK", content_type, &body).await,
        None => {
            let why = if path.starts_with("/three/") {
                "three.js is not installed where the daemon looks: apt install libjs-three, \
                 or npm install three and pass --web-three\n"
            } else {
                "no such file\n"
            };
            refuse(&mut stream, &hub.counters, "404 Not Found", why).await
        }
    }
}

/// Whether `host` (a Host header) names this gateway: `localhost` or a
/// loopback address with its port, its own address, or, when it listens on
/// every interface, any IP address with its port. Never another name: a
/// page whose name was rebound to this address (DNS rebinding) names
/// itself.
fn own_host(host: &str, listen: SocketAddr) -> bool {
    let Some((name, port)) = host.rsplit_once(':') else {
        return false;
    };
    if port != listen.port().to_string() {
        return false;
    }
    let name = name.trim_start_matches('[').trim_end_matches(']');
    if name == "localhost" {
        return true;
    }
    match name.parse::<IpAddr>() {
        Ok(ip) => ip.is_loopback() || ip == listen.ip() || listen.ip().is_unspecified(),
        Err(_) => false,
    }
}

/// The WebSocket handshake (RFC 6455 section 4.2), for pages of this
/// gateway only: another site's page in the same browser, or one that
/// rebound its name to this address, may not drive the daemon.
async fn upgrade(
    mut stream: TcpStream,
    head: Head,
    rest: Vec<u8>,
    hub: Arc<Hub>,
    id: u64,
    streams: bool,
) {
    let key = head.header("sec-websocket-key");
    let websocket = head.has_token("connection", "upgrade")
        && head.has_token("upgrade", "websocket")
        && head.header("sec-websocket-version") == Some("13");
    let (Some(key), true) = (key, websocket) else {
        let why = "not a WebSocket upgrade\n";
        return refuse(&mut stream, &hub.counters, "400 Bad Request", why).await;
    };
    let host = head.header("host").unwrap_or("");
    if !own_host(host, hub.listen) {
        let why = "not this gateway's host\n";
        return refuse(&mut stream, &hub.counters, "403 Forbidden", why).await;
    }
    // Browsers always send Origin; a program that sends none is no page.
    if let Some(origin) = head.header("origin") {
        if origin.strip_prefix("http://") != Some(host) {
            let why = "a page of another origin\n";
            return refuse(&mut stream, &hub.counters, "403 Forbidden", why).await;
        }
    }
    // The client's place is taken before any await, so the cap holds
    // however many upgrades arrive at once.
    let Ok(place) = hub.places.clone().try_acquire_owned() else {
        let why = "too many clients\n";
        return refuse(&mut stream, &hub.counters, "503 Service Unavailable", why).await;
    };
    let accept = tokio_tungstenite::tungstenite::handshake::derive_accept_key(key.as_bytes());
    let response = format!(
        "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
         Sec-WebSocket-Accept: {accept}\r\n\r\n"
    );
    if stream.write_all(response.as_bytes()).await.is_err() {
        return;
    }
    session::run(stream, rest, hub, id, streams, place).await;
}

#[cfg(test)]
mod tests {
    use super::own_host;

    #[test]
    fn only_this_gateways_own_names_are_its_host() {
        let loopback = "127.0.0.1:8080".parse().unwrap();
        for host in ["127.0.0.1:8080", "localhost:8080", "[::1]:8080"] {
            assert!(own_host(host, loopback), "{host}");
        }
        for host in [
            "evil.example:8080",
            "127.0.0.1:8081",
            "localhost",
            "10.0.0.2:8080",
            "",
        ] {
            assert!(!own_host(host, loopback), "{host}");
        }
        let every = "0.0.0.0:8080".parse().unwrap();
        assert!(own_host("10.0.0.2:8080", every));
        assert!(!own_host("evil.example:8080", every));
    }
}
