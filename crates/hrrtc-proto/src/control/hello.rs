//! `hello`, the handshake (PROTOCOL.md section 3): the first request a
//! client sends, whose result tells it the daemon's protocol version, name
//! and loaded scene. A daemon of another version answers `bad_version`
//! instead, in a shape every version keeps.

use serde::{Deserialize, Serialize};

use crate::validate::{self as check, Invalid};

/// The result of `hello`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HelloInfo {
    /// The protocol version the daemon speaks, [`crate::PROTOCOL_VERSION`].
    pub protocol: u16,
    /// The daemon's name and version, e.g. `"hrrtcd 0.1.0"`.
    pub server: String,
    /// The loaded scene's name (the scene file's `name`), `None` while no
    /// scene is loaded.
    pub scene: Option<String>,
}

/// The rules of PROTOCOL.md section 11 for a `hello` result: names that are
/// not empty and not too long.
pub(super) fn validate_hello_info(h: &HelloInfo) -> Result<(), Invalid> {
    check::text("server", &h.server, false)?;
    match &h.scene {
        Some(scene) => check::text("scene", scene, false),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{encode, EncodeError, Reply, Response};

    /// The rules are checked on the reply, so a refused name is reported
    /// where it sits in the reply's map.
    #[test]
    fn an_empty_name_in_a_hello_result_is_refused_under_result() {
        let hello = |server: &str, scene: Option<&str>| {
            Reply::ok(
                1,
                Response::Hello(HelloInfo {
                    protocol: crate::PROTOCOL_VERSION,
                    server: server.into(),
                    scene: scene.map(Into::into),
                }),
            )
        };
        let field = |reply: Reply| match encode(&reply) {
            Err(EncodeError::Invalid { source, .. }) => source.field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(hello("", None)), "result.server");
        assert_eq!(field(hello("hrrtcd 0.1.0", Some(""))), "result.scene");
        assert!(encode(&hello("hrrtcd 0.1.0", None)).is_ok());
    }
}
