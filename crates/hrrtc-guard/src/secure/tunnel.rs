//! An established CURVE connection: libzmq's frames boxed into MESSAGE
//! commands for the network, the network's opened for libzmq and read
//! through the ZMTP [`Reader`] and its rules on the way in.

use tokio::io::{AsyncRead, AsyncWrite, AsyncWriteExt, BufReader};

use super::frames::{read_frame, Fail};
use crate::curve;
use crate::relay::{Ending, WRITE_STALL};
use crate::zmtp::{frame, Reader, Rules, FLAG_COMMAND, FLAG_MORE};

/// What a MESSAGE adds to the frame it carries: its name, the nonce, the
/// MAC and the flags byte.
const MESSAGE_OVERHEAD: usize = 8 + 8 + 16 + 1;

/// After the handshakes: boxes libzmq's frames for the network and opens
/// the network's for libzmq, until either side ends.
pub(super) async fn relay<U, T>(
    outside: U,
    inside: T,
    mut sealer: curve::Sealer,
    mut opener: curve::Opener,
    mut reader: Reader,
    rules: Rules,
) -> Ending
where
    U: AsyncRead + AsyncWrite + Unpin,
    T: AsyncRead + AsyncWrite + Unpin,
{
    let (or, mut ow) = tokio::io::split(outside);
    let (ir, mut iw) = tokio::io::split(inside);
    let (mut or, mut ir) = (BufReader::new(or), BufReader::new(ir));
    let max = rules.max_message.max(rules.max_command);
    let inward = async {
        loop {
            // libzmq sends MESSAGE in a plain frame, not a command frame.
            let (_, body) = read_frame(&mut or, max + MESSAGE_OVERHEAD).await?;
            if let Some(reason) = curve::error_reason(&body) {
                tracing::warn!("the CURVE peer closed the connection: {reason}");
                return Err(Fail::Closed);
            }
            let (flags, data) = opener.read_message(&body)?;
            let mut f = if flags & curve::COMMAND != 0 {
                FLAG_COMMAND
            } else {
                0
            };
            if flags & curve::MORE != 0 {
                f |= FLAG_MORE;
            }
            let bytes = frame(f, &data);
            reader.feed(&bytes).map_err(Fail::Breach)?;
            iw.write_all(&bytes).await?;
        }
    };
    let outward = async {
        loop {
            // libzmq's frames, bounded only so that a bug cannot ask for
            // terabytes.
            let (flags, body) = read_frame(&mut ir, 1 << 31).await?;
            let mut f = 0;
            if flags & FLAG_COMMAND != 0 {
                f |= curve::COMMAND;
            }
            if flags & FLAG_MORE != 0 {
                f |= curve::MORE;
            }
            let m = sealer.message(f, &body);
            // As libzmq frames it: a plain frame, the MORE flag inside the box.
            let bytes = frame(0, &m);
            let write = ow.write_all(&bytes);
            match tokio::time::timeout(WRITE_STALL, write).await {
                Ok(r) => r?,
                // A peer that takes nothing (see `WRITE_STALL`).
                Err(_) => return Err(Fail::Closed),
            }
        }
    };
    let r: Result<(), Fail> = tokio::select! {
        r = inward => r,
        r = outward => r,
    };
    match r {
        Ok(()) => Ending::Closed,
        Err(f) => f.into(),
    }
}
