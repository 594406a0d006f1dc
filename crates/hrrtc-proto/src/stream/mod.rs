//! The PUB/SUB streams' messages, one file per message (being split out of
//! one file; see issue 21).

mod status;

pub use status::*;
