//! What goes wrong with a request: the structured error of an error reply
//! (`{code, message}`), the codes a client acts on (PROTOCOL.md section 10's
//! error code table), and the [`Rejection`] of a frame that is not a
//! request, which still owes the client a reply.

use serde::{Deserialize, Serialize};

use crate::codec::DecodeError;

/// A structured error: a code to act on and a message for a person.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ReplyError {
    pub code: ErrorCode,
    pub message: String,
}

/// What went wrong with a request.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// Not a request: undecodable, oversized, no `id` or `cmd`, an argument
    /// of the wrong type or one the command does not take.
    BadRequest,
    /// A `cmd` the daemon does not know.
    UnknownCommand,
    /// The request's `v` is not the daemon's protocol version.
    BadVersion,
    /// An argument of the right type that breaks a rule: a real that is not
    /// finite, a number out of its range, a string none of an enum's
    /// values, an empty or over-long name or path.
    InvalidParam,
    /// The command needs a scene and none is loaded.
    NoScene,
    /// `get_path` before any solution.
    NoPath,
    /// `load_scene` could not read or accept the scene file.
    SceneError,
    /// The daemon failed; the message says how.
    Internal,
}

impl ErrorCode {
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::BadRequest => "bad_request",
            ErrorCode::UnknownCommand => "unknown_command",
            ErrorCode::BadVersion => "bad_version",
            ErrorCode::InvalidParam => "invalid_param",
            ErrorCode::NoScene => "no_scene",
            ErrorCode::NoPath => "no_path",
            ErrorCode::SceneError => "scene_error",
            ErrorCode::Internal => "internal",
        }
    }
}

impl std::fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A request frame the daemon refuses, with what to tell the client.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{code}: {cause}")]
pub struct Rejection {
    /// The request's `id`, if it could be read.
    pub id: Option<u64>,
    pub code: ErrorCode,
    pub cause: DecodeError,
}

impl Rejection {
    pub(super) fn new(id: Option<u64>, cause: DecodeError) -> Self {
        let code = match cause {
            DecodeError::BadVersion { .. } => ErrorCode::BadVersion,
            DecodeError::Invalid { .. } => ErrorCode::InvalidParam,
            DecodeError::Oversized { .. }
            | DecodeError::Undecodable { .. }
            | DecodeError::UnknownTopic { .. } => ErrorCode::BadRequest,
        };
        Rejection { id, code, cause }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_codes_display_as_on_the_wire() {
        for code in [
            ErrorCode::BadRequest,
            ErrorCode::SceneError,
            ErrorCode::NoPath,
        ] {
            assert_eq!(serde_json::to_value(code).unwrap(), code.as_str());
            assert_eq!(code.to_string(), code.as_str());
        }
    }
}
