//! The gateway's HTTP side: a request head read within limits (size, time)
//! and parsed by `httparse`, then either a file of the page or the upgrade
//! to a WebSocket, which `tokio-tungstenite` answers once the gateway's own
//! rules let it (this gateway's host, a page of its origin, a free place).
//! One request per connection; anything else is answered with its status
//! code and counted as refused. A connection takes one of the
//! [`MAX_CONNECTIONS`] slots only once its head is in: until then it waits
//! in a pool of [`HEADS`], whose oldest a newcomer closes when it is full.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::StatusCode;
use tokio_tungstenite::tungstenite::Error;

use super::places::Reservation;
use super::replay::Replay;
use super::{assets, session, Counters, Hub, MAX_CONNECTIONS, SEND_TIMEOUT};
use crate::shutdown::Shutdown;

/// The largest request head (request line and headers).
const MAX_HEAD: usize = 8 * 1024;
/// How long a client has to send its request head.
const HEAD_TIMEOUT: Duration = Duration::from_secs(5);
/// The pause after a failed accept.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);
/// Connections still sending their request head, at most: they hold no
/// connection slot, and when there are more the oldest is closed. A
/// browser sends its head at once; a slow client (slowloris) that sends a
/// byte now and then only takes the place of another slow one.
const HEADS: usize = 128;

/// The connections still sending their head, oldest first.
type HeadQueue = std::collections::VecDeque<(u64, tokio::task::AbortHandle)>;
type Heads = std::sync::Mutex<HeadQueue>;

pub async fn serve(listener: std::net::TcpListener, hub: Arc<Hub>, mut shutdown: Shutdown) {
    let listener = match TcpListener::from_std(listener) {
        Ok(l) => l,
        Err(e) => {
            tracing::error!("web: cannot listen: {e}");
            return;
        }
    };
    let slots = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let heads: Arc<Heads> = Arc::default();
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
        let mut waiting = lock(&heads);
        if waiting.len() >= HEADS {
            if let Some((_, task)) = waiting.pop_front() {
                task.abort();
                Counters::add(&hub.counters.refused);
            }
        }
        next_id += 1;
        let (hub, id, slots, mine) = (hub.clone(), next_id, slots.clone(), heads.clone());
        let task = tokio::spawn(async move {
            let mut stream = stream;
            let _ = stream.set_nodelay(true);
            let head = tokio::time::timeout(HEAD_TIMEOUT, read_head(&mut stream)).await;
            lock(&mine).retain(|(i, _)| *i != id);
            // The head is in: now the connection takes a slot.
            let Ok(slot) = slots.try_acquire_owned() else {
                Counters::add(&hub.counters.refused);
                return;
            };
            connection(stream, head, hub, id).await;
            drop(slot);
        });
        if !task.is_finished() {
            waiting.push_back((id, task.abort_handle()));
        }
    }
}

fn lock(heads: &Heads) -> std::sync::MutexGuard<'_, HeadQueue> {
    heads.lock().unwrap_or_else(|p| p.into_inner())
}

/// A parsed request head.
struct Head {
    method: String,
    path: String,
    /// Names in lower case, in the order sent.
    headers: Vec<(String, String)>,
    /// Its length in bytes.
    len: usize,
}

impl Head {
    /// The last value of header `name` (lower case).
    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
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

/// Reads up to the end of the head; returns it and every byte read (the
/// head and what came after it).
async fn read_head(stream: &mut TcpStream) -> Result<(Head, Vec<u8>), NoHead> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 1024];
    loop {
        let n = stream.read(&mut chunk).await.map_err(|_| NoHead::Bad)?;
        if n == 0 {
            return Err(if buf.is_empty() {
                NoHead::Nothing
            } else {
                NoHead::Bad
            });
        }
        let from = buf.len().saturating_sub(2);
        buf.extend_from_slice(&chunk[..n]);
        // Parsed once a blank line has come (a client that sends a byte at
        // a time is not parsed a byte at a time).
        let blank = |w: &[u8]| w.starts_with(b"\n\n") || w == b"\n\r\n";
        let ended = buf[from..].windows(3).any(blank) || buf.ends_with(b"\n\n");
        match ended.then(|| parse_head(&buf)) {
            Some(Ok(Some(head))) if head.len <= MAX_HEAD => return Ok((head, buf)),
            Some(Ok(None)) | None if buf.len() < MAX_HEAD => {}
            _ => return Err(NoHead::Bad),
        }
    }
}

/// The head at the start of `buf`; `None` while it is incomplete.
fn parse_head(buf: &[u8]) -> Result<Option<Head>, httparse::Error> {
    // Room for as many headers as the largest head can hold ("a:" and a
    // line end each), so that httparse adds no limit of its own.
    let mut headers = vec![httparse::EMPTY_HEADER; MAX_HEAD / 4];
    let mut request = httparse::Request::new(&mut headers);
    let httparse::Status::Complete(len) = request.parse(buf)? else {
        return Ok(None);
    };
    // The head is text, as the gateway has always required.
    if std::str::from_utf8(&buf[..len]).is_err() {
        return Err(httparse::Error::Token);
    }
    let value = |v: &[u8]| String::from_utf8_lossy(v).trim().to_string();
    Ok(Some(Head {
        method: request.method.unwrap_or_default().to_string(),
        path: request.path.unwrap_or_default().to_string(),
        headers: request
            .headers
            .iter()
            .map(|h| (h.name.to_ascii_lowercase(), value(h.value)))
            .collect(),
        len,
    }))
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

/// What reading a request head came to: the head, no head, or no head in
/// time.
type HeadRead = Result<Result<(Head, Vec<u8>), NoHead>, tokio::time::error::Elapsed>;

async fn connection(mut stream: TcpStream, head: HeadRead, hub: Arc<Hub>, id: u64) {
    let Ok(head) = head else {
        Counters::add(&hub.counters.refused);
        return;
    };
    let (head, read) = match head {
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
        return upgrade(stream, head, read, hub, id, streams).await;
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
    read: Vec<u8>,
    hub: Arc<Hub>,
    id: u64,
    streams: bool,
) {
    // Answered here: tungstenite closes such a request without a word.
    let websocket = head.has_token("connection", "upgrade")
        && head.has_token("upgrade", "websocket")
        && head.header("sec-websocket-version") == Some("13")
        && head.header("sec-websocket-key").is_some();
    if !websocket {
        let why = "not a WebSocket upgrade\n";
        return refuse(&mut stream, &hub.counters, "400 Bad Request", why).await;
    }
    let refusal = if !own_host(head.header("host").unwrap_or(""), hub.listen) {
        Some((StatusCode::FORBIDDEN, "not this gateway's host\n"))
    } else if !own_origin(&head) {
        Some((StatusCode::FORBIDDEN, "a page of another origin\n"))
    } else {
        None
    };
    // A place, taken before the handshake so that the cap holds however
    // many upgrades arrive at once: a free one, or the one a client silent
    // long enough gives up.
    let peer = stream
        .peer_addr()
        .map_or(IpAddr::from([0, 0, 0, 0]), |a| a.ip());
    let mut place = match refusal {
        Some(_) => None,
        None => take_place(&hub, id, peer).await,
    };
    // Whether the rules refused (and counted) it, so that a refusal whose
    // answer then times out is not counted twice.
    let mut refused = false;
    let rules = |_: &Request, response: Response| {
        let refusal = match (refusal, &place) {
            (Some(r), _) => r,
            (None, Some(_)) => return Ok(response),
            (None, None) => (StatusCode::SERVICE_UNAVAILABLE, "too many clients\n"),
        };
        refused = true;
        Counters::add(&hub.counters.refused);
        Err(refusal_response(refusal.0, refusal.1))
    };
    let replay = Replay::new(stream, read, head.len);
    let handshake =
        tokio_tungstenite::accept_hdr_async_with_config(replay, rules, Some(session::config()));
    let ws = match tokio::time::timeout(SEND_TIMEOUT, handshake).await {
        Ok(Ok(ws)) => ws,
        // Refused by the rules (counted), or the client gone.
        Ok(Err(Error::Http(_) | Error::Io(_) | Error::ConnectionClosed)) => return,
        // Refused by tungstenite's own checks (a key that is not 16 bytes
        // in base64, HTTP/1.0), or a client that does not take the answer.
        Ok(Err(_)) | Err(_) => {
            if !refused {
                Counters::add(&hub.counters.refused);
            }
            return;
        }
    };
    let Some((permit, reservation)) = place.take() else {
        return;
    };
    session::run(ws, hub, id, streams, permit, reservation).await;
}

/// How long a newcomer waits for the place of the client it closed.
const EVICTION_WAIT: Duration = Duration::from_secs(1);

/// A WebSocket place: a free one, else the one of the client silent
/// longest (never the driver's), once it has closed; `None` when `peer`
/// already holds its share, or every holder spoke lately. The client counts
/// against its address from now on (the reservation), so upgrades that
/// arrive together cannot pass the per-address cap.
async fn take_place(
    hub: &Arc<Hub>,
    id: u64,
    peer: IpAddr,
) -> Option<(OwnedSemaphorePermit, Reservation)> {
    let reservation = Reservation::take(hub, id, peer)?;
    if let Ok(p) = hub.places.clone().try_acquire_owned() {
        return Some((p, reservation));
    }
    let driver = crate::latest::lock(&hub.driver).map(|(id, _)| id);
    if !hub.holders.evict_for_newcomer(driver, Instant::now()) {
        return None;
    }
    let permit = tokio::time::timeout(EVICTION_WAIT, hub.places.clone().acquire_owned())
        .await
        .ok()
        .and_then(Result::ok)?;
    Some((permit, reservation))
}

/// Browsers always send Origin; a program that sends none is no page.
fn own_origin(head: &Head) -> bool {
    let host = head.header("host").unwrap_or("");
    head.header("origin")
        .is_none_or(|origin| origin.strip_prefix("http://") == Some(host))
}

/// A refusal of the upgrade, as [`respond`] writes one.
fn refusal_response(status: StatusCode, why: &str) -> ErrorResponse {
    let mut r = ErrorResponse::new(Some(why.to_string()));
    *r.status_mut() = status;
    let headers = r.headers_mut();
    for (name, value) in [
        ("Content-Type", "text/plain; charset=utf-8".to_string()),
        ("Content-Length", why.len().to_string()),
        ("Cache-Control", "no-cache".to_string()),
        ("X-Content-Type-Options", "nosniff".to_string()),
        ("Connection", "close".to_string()),
    ] {
        if let Ok(v) = value.parse() {
            headers.insert(name, v);
        }
    }
    r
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
