//! The control socket's requests and replies, one file per part of the
//! exchange (being split out of one file; see issue 21).

mod error;
mod hello;
mod params;
mod request;

pub use error::{ErrorCode, Rejection, ReplyError};
pub use hello::HelloInfo;
pub use params::{ContactRule, ParamValues, Params, Shooter};
pub use request::*;
