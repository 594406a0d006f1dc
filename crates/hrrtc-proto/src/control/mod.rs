//! The control socket: a client's [`Request`] and the daemon's [`Reply`]
//! (PROTOCOL.md section 10). A ZeroMQ REP socket must answer every request
//! before it can take the next, so [`decode_request`] turns any frame,
//! however malformed, into either a request or a [`Rejection`] that carries
//! the structured error reply to send back.
//!
//! One file for each side of the exchange and for each request family that
//! has types of its own:
//! - `request`: the envelope `{v, id, cmd, ...}`, the twelve commands and
//!   their argument keys, and [`decode_request`];
//! - `reply`: the envelope `{v, id, ok, cmd, error, result}`, what each
//!   command returns, and the rules a result keeps;
//! - `error`: the error codes and the [`Rejection`] of a frame that is not
//!   a request;
//! - `hello`: the handshake's result;
//! - `params`: `set_params` and `get_params`, with the shooter and the
//!   contact rule.
//!
//! The other commands have no types of their own. `get_status` and
//! `get_path` return the [`Status`](crate::Status) and [`Path`](crate::Path)
//! that are also published on their streams ([`crate::stream`]); `get_scene`
//! and `get_mesh` return [`crate::scene`]'s pages; `load_scene`, `start`,
//! `pause`, `reset` and `shutdown` return an empty map.

mod error;
mod hello;
mod params;
mod reply;
mod request;

pub use error::{ErrorCode, Rejection, ReplyError};
pub use hello::HelloInfo;
pub use params::{ContactRule, ParamValues, Params, Shooter};
pub use reply::{Reply, Response};
pub use request::{decode_request, Command, Request};
