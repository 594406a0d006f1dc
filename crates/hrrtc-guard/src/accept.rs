//! The accept loop of one guarded socket: each connection is admitted
//! through the socket's [`Gate`] and relayed as a task of its own; closing
//! stops new connections and gives open ones a moment to finish.

use std::net::IpAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::{TcpListener, TcpStream, UnixListener, UnixStream};
use tokio::task::{AbortHandle, JoinSet};

use crate::gate::{Gate, Slot};
use crate::relay::Ending;
use crate::runtime;

/// How long a closing guard waits for its relays to pass on what libzmq
/// still sends (the reply to `shutdown`, say) once libzmq's side closes.
const FLUSH: Duration = Duration::from_millis(500);

/// Waits for `relays` to end, at most [`FLUSH`], then aborts the rest and
/// says so on `done`.
async fn flush(mut relays: JoinSet<()>, done: std::sync::mpsc::SyncSender<()>) {
    let _ =
        tokio::time::timeout(FLUSH, async { while relays.join_next().await.is_some() {} }).await;
    relays.abort_all();
    let _ = done.send(());
}

/// Closes a guard's accept loop when dropped: no new connections, open ones
/// get [`FLUSH`] to finish, and the drop returns once they have.
pub(crate) struct Closer {
    close: Option<tokio::sync::oneshot::Sender<()>>,
    done: std::sync::mpsc::Receiver<()>,
    task: Option<AbortHandle>,
}

impl Closer {
    #[allow(clippy::type_complexity)]
    fn new() -> (
        Closer,
        tokio::sync::oneshot::Receiver<()>,
        std::sync::mpsc::SyncSender<()>,
    ) {
        let (close, close_rx) = tokio::sync::oneshot::channel();
        let (done_tx, done) = std::sync::mpsc::sync_channel(1);
        (
            Closer {
                close: Some(close),
                done,
                task: None,
            },
            close_rx,
            done_tx,
        )
    }

    fn with(mut self, task: AbortHandle) -> Closer {
        self.task = Some(task);
        self
    }
}

impl Drop for Closer {
    fn drop(&mut self) {
        if let Some(close) = self.close.take() {
            let _ = close.send(());
        }
        let _ = self.done.recv_timeout(FLUSH + Duration::from_millis(100));
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

/// A guard's listening socket: TCP for a bound socket's peers, Unix for
/// the libzmq behind a connecting socket.
pub(crate) enum Listener {
    Tcp(TcpListener),
    Unix(UnixListener),
}

/// An accepted connection, and the peer's address when it has one.
pub(crate) enum Conn {
    Tcp(TcpStream),
    Unix(UnixStream),
}

impl Listener {
    async fn accept(&self) -> std::io::Result<(Conn, Option<IpAddr>)> {
        match self {
            Listener::Tcp(l) => l.accept().await.map(|(s, a)| (Conn::Tcp(s), Some(a.ip()))),
            Listener::Unix(l) => l.accept().await.map(|(s, _)| (Conn::Unix(s), None)),
        }
    }
}

/// Accepts connections on `listener` until the returned [`Closer`] is
/// dropped, admits each through `gate`, and runs `relay` on it as a task of
/// its own; the ending is counted.
pub(crate) fn accept_loop<R, F>(listener: Listener, gate: Arc<Gate>, relay: R) -> Closer
where
    R: Fn(Conn, Arc<Gate>, Slot) -> F + Send + 'static,
    F: std::future::Future<Output = Ending> + Send + 'static,
{
    let (closer, mut close, done) = Closer::new();
    let task = runtime()
        .spawn(async move {
            let mut relays = JoinSet::new();
            loop {
                tokio::select! {
                    _ = &mut close => break,
                    accepted = listener.accept() => {
                        let Ok((conn, peer)) = accepted else {
                            // Out of descriptors, say: wait rather than spin.
                            tokio::time::sleep(Duration::from_millis(10)).await;
                            continue;
                        };
                        let (slot, id) = gate.admit(peer);
                        let g = gate.clone();
                        let run = relay(conn, gate.clone(), slot);
                        let task = relays.spawn(async move {
                            let ending = run.await;
                            g.ended(ending);
                        });
                        gate.register(id, peer, task);
                    }
                    Some(_) = relays.join_next(), if !relays.is_empty() => {}
                }
            }
            drop(listener);
            flush(relays, done).await;
        })
        .abort_handle();
    closer.with(task)
}
