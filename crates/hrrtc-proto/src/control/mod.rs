//! The control socket's requests and replies, one file per part of the
//! exchange (being split out of one file; see issue 21).

mod request;

pub use request::*;
