//! A connection whose first bytes were already read (the request head and
//! whatever came after it), read again before the socket's own: the head
//! goes to the WebSocket handshake, which reads it itself, and the bytes
//! after it to the WebSocket.
//!
//! Each read returns bytes of one piece only, the head first: the handshake
//! stops reading at the head's end, and sees nothing after it that it would
//! refuse as junk.

use std::collections::VecDeque;
use std::io;
use std::pin::Pin;
use std::task::{Context, Poll};

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;

pub struct Replay {
    pieces: VecDeque<Vec<u8>>,
    stream: TcpStream,
}

impl Replay {
    /// `stream` after `read`, of which the first `head` bytes are the head.
    pub fn new(stream: TcpStream, mut read: Vec<u8>, head: usize) -> Replay {
        let rest = read.split_off(head.min(read.len()));
        let pieces = [read, rest].into_iter().filter(|p| !p.is_empty());
        Replay {
            pieces: pieces.collect(),
            stream,
        }
    }
}

impl AsyncRead for Replay {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let Some(piece) = self.pieces.front_mut() else {
            return Pin::new(&mut self.stream).poll_read(cx, buf);
        };
        let n = piece.len().min(buf.remaining());
        buf.put_slice(&piece[..n]);
        piece.drain(..n);
        if piece.is_empty() {
            self.pieces.pop_front();
        }
        Poll::Ready(Ok(()))
    }
}

impl AsyncWrite for Replay {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        Pin::new(&mut self.stream).poll_write(cx, buf)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_flush(cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.stream).poll_shutdown(cx)
    }
}
