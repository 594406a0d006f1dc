//! What the integration tests share: the canonical value of every golden
//! fixture, a way to write frames that bypass the encoder's checks, and a
//! seeded random source.

#![allow(dead_code)]

use std::f64::consts::{FRAC_1_SQRT_2, PI};
use std::fmt::Debug;

use hrrtc_proto::*;
use serde::Serialize;

/// A message laid out as on the wire (`v` first), without the encoder's
/// validation: for writing frames the encoder would refuse.
#[derive(Serialize)]
pub struct Versioned<'a, T: ?Sized> {
    pub v: u16,
    #[serde(flatten)]
    pub body: &'a T,
}

/// `body` as a frame with version `v`, unchecked.
pub fn raw<T: Serialize + ?Sized>(v: u16, body: &T) -> Vec<u8> {
    rmp_serde::to_vec_named(&Versioned { v, body }).unwrap()
}

/// A JSON value as a MessagePack frame (maps stay maps, numbers keep their
/// integer or float kind).
pub fn pack(value: &serde_json::Value) -> Vec<u8> {
    rmp_serde::to_vec_named(value).unwrap()
}

/// The wire form of `value` as JSON, `v` included.
pub fn wire_json<T: Serialize + ?Sized>(value: &T) -> serde_json::Value {
    serde_json::to_value(Versioned {
        v: PROTOCOL_VERSION,
        body: value,
    })
    .unwrap()
}

/// One golden fixture's message, whatever its type.
pub trait Golden {
    fn encoded(&self) -> Vec<u8>;
    fn json(&self) -> serde_json::Value;
    fn pretty_json(&self) -> String;
    /// Decodes `bytes` as this message's type and compares with `self`.
    fn decodes_to_self(&self, bytes: &[u8]) -> Result<(), String>;
    /// Decodes `bytes` as this message's type.
    fn decode_as_own_type(&self, bytes: &[u8]) -> Result<(), DecodeError>;
}

impl<M: Message + Serialize + PartialEq + Debug> Golden for M {
    fn encoded(&self) -> Vec<u8> {
        encode(self).unwrap()
    }

    fn json(&self) -> serde_json::Value {
        wire_json(self)
    }

    fn pretty_json(&self) -> String {
        let wire = Versioned {
            v: PROTOCOL_VERSION,
            body: self,
        };
        serde_json::to_string_pretty(&wire).unwrap() + "\n"
    }

    fn decodes_to_self(&self, bytes: &[u8]) -> Result<(), String> {
        match decode::<M>(bytes) {
            Ok(m) if &m == self => Ok(()),
            Ok(m) => Err(format!("decoded {m:?}, expected {self:?}")),
            Err(e) => Err(format!("does not decode: {e}")),
        }
    }

    fn decode_as_own_type(&self, bytes: &[u8]) -> Result<(), DecodeError> {
        decode::<M>(bytes).map(drop)
    }
}

/// A 10° turn about Z, the part slightly turned while it slides on the wall.
pub const TURNED: Quat = [0.0, 0.0, 0.087_155_742_747_658_17, 0.996_194_698_091_745_5];

/// 0.1 rad about Z.
pub const TURNED_A_LITTLE: Quat = [0.0, 0.0, 0.049_979_169_270_678_33, 0.998_750_260_394_966_1];

/// The goal's orientation in `wall_hole`: 90° about Z.
pub const QUARTER_TURN: Quat = [0.0, 0.0, FRAC_1_SQRT_2, FRAC_1_SQRT_2];

/// The operator slides the cube of `wall_hole` along the wall's face
/// (x = -0.025), up and towards the hole, pushing against it. The cube,
/// turned 10° about z, rests 0.4 mm off the face (the device's collision
/// response keeps it out), with its edge nearest the wall at y = 0.0094; the
/// handle is pressed 3.8 mm further in.
pub fn device_state_contact() -> DeviceState {
    DeviceState {
        frame_id: "scene".into(),
        seq: 48_213,
        t: 192.852,
        pose: Pose::new([-0.0833, 0.05, 0.0], TURNED),
        handle: Pose::new([-0.0795, 0.0508, -0.0002], TURNED),
        force: [2.4, 0.6, -0.3],
        torque: [0.0, 0.0, 0.012],
        contact: Some(Contact {
            point: [-0.025, CONTACT_Y, 0.0],
            normal: [-1.0, 0.0, 0.0],
            depth: 0.0,
        }),
        delta_p: Some([0.0, 0.0012, 0.0004]),
    }
}

/// Where the turned cube's edge nearest the wall meets it:
/// 0.05 + 0.05 (sin 10° − cos 10°).
pub const CONTACT_Y: f64 = 0.009_442;

/// The cube in free space near the start, moving towards the wall.
pub fn device_state_free() -> DeviceState {
    DeviceState {
        frame_id: "scene".into(),
        seq: 1_207,
        t: 4.828,
        pose: Pose::new([-0.31, -0.21, -0.17], Pose::IDENTITY.orientation),
        handle: Pose::new([-0.31, -0.21, -0.17], Pose::IDENTITY.orientation),
        force: [0.35, 0.28, 0.22],
        torque: [0.0, 0.0, 0.0],
        contact: None,
        delta_p: None,
    }
}

pub fn feedback_contact() -> Feedback {
    Feedback {
        seq: 48_190,
        t: 193.441,
        device_seq: 48_213,
        device_t: 192.852,
        force: [0.0, 0.0, 0.0],
        torque: [0.0, 0.0, 0.0],
        mode: Mode::Contact,
        // Through the mean of the part's vertices within 1 mm of the
        // lowest above the plane: the two ends of the cube's nearest edge.
        plane: Some(ContactPlane {
            point: [-0.025, CONTACT_Y, 0.0],
            normal: [-1.0, 0.0, 0.0],
            tangent: [0.0, 1.0, 0.0],
        }),
        ellipse: Some(contact_ellipse()),
        pose: Some(device_state_contact().pose),
        handle: Some(device_state_contact().handle),
        received_t: Some(193.439),
    }
}

/// The ellipse of [`feedback_contact`], by equations 1–3 from
/// [`device_state_contact`]'s force and Δp, at the status fixture's spread
/// scale 0.35 and the default gain 0.004 m²/N.
fn contact_ellipse() -> Ellipse {
    let f = device_state_contact().force;
    let norm = f.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Equation 1, with -n = +x.
    let phi = (f[0] / norm).acos();
    // Equation 2: the axes' ratio.
    let ratio = (4.0 * phi).exp();
    let area = 0.004 * norm * 0.35 * 0.35;
    let semi_minor = (area / PI / ratio).sqrt();
    // Equation 3: θ from Δ_t = (0, 0.0012, 0.0004) on the plane, from t_c =
    // y towards n × t_c = -z: negative.
    let theta = (-0.0004f64).atan2(0.0012);
    Ellipse {
        center: [-0.025, CONTACT_Y, 0.0],
        normal: [-1.0, 0.0, 0.0],
        tangent: [0.0, 1.0, 0.0],
        major_axis: [0.0, theta.cos(), -theta.sin()],
        semi_major: semi_minor * ratio,
        semi_minor,
        theta,
        phi,
        area: PI * semi_minor * ratio * semi_minor,
    }
}

/// After the solution: the guidance spring pulls the part towards the path.
pub fn feedback_guiding() -> Feedback {
    Feedback {
        seq: 61_002,
        t: 244.119,
        device_seq: 61_025,
        device_t: 243.53,
        // 5 mm above the path's middle segment (k = 200 N/m: 1 N down), the
        // push along it (1 N in x), and 0.1 rad off its orientation about z
        // (k_r = 0.5 N·m/rad: 0.05 N·m back).
        force: [1.0, 0.0, -1.0],
        torque: [0.0, 0.0, -0.05],
        mode: Mode::Guiding,
        plane: None,
        ellipse: None,
        // Every feedback the daemon sends echoes the state it answers.
        pose: Some(Pose::new([0.0, 0.15, 0.155], TURNED_A_LITTLE)),
        handle: Some(Pose::new([0.004, 0.15, 0.152], TURNED_A_LITTLE)),
        received_t: Some(244.118),
    }
}

pub fn status() -> Status {
    Status {
        t: 193.46,
        state: PlannerState::Running,
        iterations: 46_213,
        iterations_per_s: 3_912.5,
        // At least the accepted samples and the start and goal.
        nodes: 1_880,
        edges: 1_901,
        components: 3,
        collision_checks: 412_877,
        alpha: 0.3,
        solved: false,
        link: Link::Up,
        device_states: 48_190,
        sources: Sources {
            random: SourceCounts {
                drawn: 33_749,
                accepted: 1_204,
                rejected: 32_545,
            },
            operator: SourceCounts {
                drawn: 12_120,
                accepted: 612,
                rejected: 11_508,
            },
            contact: SourceCounts {
                drawn: 344,
                accepted: 57,
                rejected: 287,
            },
            projected: SourceCounts {
                drawn: 95,
                accepted: 81,
                rejected: 14,
            },
            // A quarter of the contact iterations, as the planner draws them.
            inserted: SourceCounts {
                drawn: 86,
                accepted: 9,
                rejected: 77,
            },
            unchanged: 0,
        },
        dropped: Dropped {
            undecodable: 2,
            unknown_topic: 1,
            bad_version: 0,
            invalid: 3,
            oversized: 0,
            seq_gaps: 4,
        },
        elapsed_s: 181.07,
        scene: Some("wall_hole".into()),
        generation: 3,
        roadmap_full: false,
        connections: Connections {
            accepted: 14,
            refused: 0,
            evicted: 2,
            handshake_timeouts: 1,
            greeting: 3,
            flags: 0,
            message_bytes: 1,
            message_parts: 1,
            command: 0,
            subscriptions: 0,
            authentication: 1,
        },
        web: Web {
            clients: 1,
            accepted: 3,
            refused: 1,
            closed: 1,
            dropped_in: 2,
            dropped_out: 40,
            device_states: 0,
        },
        projection: Projection {
            mean_mm: 1.9,
            max_mm: 4.25,
            mean_deg: 0.8,
            max_deg: 6.5,
        },
        adaptive: Adaptive {
            spread_scale: 0.35,
            alpha: 0.5,
            operator_stuck: true,
        },
    }
}

pub fn roadmap_delta() -> RoadmapDelta {
    RoadmapDelta {
        seq: 41,
        generation: 3,
        first_node: 1_870,
        first_edge: Some(1_898),
        nodes: vec![
            Pose::new([-0.118, 0.142, 0.097], TURNED),
            Pose::new([-0.0859, 0.05, 0.0], TURNED),
            Pose::new([-0.078, 0.061, 0.064], Pose::IDENTITY.orientation),
        ],
        edges: vec![[1_870, 1_412], [1_871, 1_870], [1_872, 1_871]],
        sources: vec![
            WaypointSource::Random,
            WaypointSource::Contact,
            WaypointSource::Operator,
        ],
    }
}

pub fn path() -> Path {
    let mut path = Path {
        waypoints: vec![
            Pose::new([-0.35, -0.25, -0.2], Pose::IDENTITY.orientation),
            Pose::new([-0.12, 0.15, 0.15], Pose::IDENTITY.orientation),
            Pose::new([0.12, 0.15, 0.15], Pose::IDENTITY.orientation),
            Pose::new([0.35, 0.25, 0.25], QUARTER_TURN),
        ],
        length: 0.0,
        time_s: 212.4,
        sources: vec![
            WaypointSource::Start,
            WaypointSource::Operator,
            WaypointSource::Random,
            WaypointSource::Goal,
        ],
    };
    path.length = metric_length(&path.waypoints, PATH_PART_RADIUS);
    path
}

/// The radius of `wall_hole`'s 0.1 m cube about its centre (m).
pub const PATH_PART_RADIUS: f64 = 0.086_602_540_378_443_87;

/// A path's length by the documented metric: translation plus the part's
/// radius times the rotation angle, summed over the segments.
pub fn metric_length(waypoints: &[Pose], radius: f64) -> f64 {
    waypoints
        .windows(2)
        .map(|w| {
            let (a, b) = (&w[0], &w[1]);
            let d: f64 = (0..3)
                .map(|i| (b.position[i] - a.position[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            let dot: f64 = (0..4)
                .map(|i| a.orientation[i] * b.orientation[i])
                .sum::<f64>()
                .abs()
                .min(1.0);
            d + radius * 2.0 * dot.acos()
        })
        .sum()
}

pub fn request(id: u64, command: Command) -> Request {
    Request { id, command }
}

pub fn all_params() -> Params {
    Params {
        alpha: Some(0.7),
        ellipse_gain: Some(0.0005),
        ellipse_min_area: Some(0.0001),
        ellipse_max_area: Some(0.01),
        contact: Some(true),
        shooter: Some(Shooter::Hrrtc),
        seed: Some(42),
    }
}

/// The frame of a request from a client that speaks protocol version 2.
/// `request_start` from a client of protocol version 1.
pub fn request_old_version() -> Vec<u8> {
    raw(1, &request(5, Command::Start))
}

pub fn param_values() -> ParamValues {
    ParamValues {
        alpha: 0.1,
        ellipse_gain: 0.004,
        ellipse_min_area: 0.0001,
        ellipse_max_area: 0.1,
        contact: true,
        shooter: Shooter::Hrrtc,
        seed: 1,
        ellipse_max_phi: 1.0,
        contact_threshold: 0.003,
        contact_band: 0.002,
        contact_rule: ContactRule::FollowSurfaces,
        resolution: Some(0.005),
        yaw_spread: 0.2,
        tilt_spread: 0.05,
    }
}

/// Every golden fixture: its file name (without extension) and its message.
pub fn canonical() -> Vec<(&'static str, Box<dyn Golden>)> {
    let bad_version = decode_request(&request_old_version()).unwrap_err().reply();
    let unreadable = decode_request(&[0x93, 0x01, 0x02, 0x03])
        .unwrap_err()
        .reply();
    vec![
        ("device_state", Box::new(device_state_contact())),
        ("device_state_free", Box::new(device_state_free())),
        ("feedback", Box::new(feedback_contact())),
        ("feedback_guiding", Box::new(feedback_guiding())),
        ("status", Box::new(status())),
        ("roadmap_delta", Box::new(roadmap_delta())),
        ("path", Box::new(path())),
        (
            "request_hello",
            Box::new(request(
                1,
                Command::Hello {
                    client: "hrrtc-arm 0.1.0".into(),
                },
            )),
        ),
        (
            "request_load_scene",
            Box::new(request(
                2,
                Command::LoadScene {
                    path: "wall_hole".into(),
                },
            )),
        ),
        (
            "request_set_params",
            Box::new(request(3, Command::SetParams(all_params()))),
        ),
        (
            "request_set_params_alpha",
            Box::new(request(
                4,
                Command::SetParams(Params {
                    alpha: Some(0.5),
                    ..Params::default()
                }),
            )),
        ),
        (
            "request_get_params",
            Box::new(request(11, Command::GetParams)),
        ),
        ("request_start", Box::new(request(5, Command::Start))),
        ("request_pause", Box::new(request(6, Command::Pause))),
        ("request_reset", Box::new(request(7, Command::Reset))),
        (
            "request_get_status",
            Box::new(request(8, Command::GetStatus)),
        ),
        ("request_get_path", Box::new(request(9, Command::GetPath))),
        ("request_shutdown", Box::new(request(10, Command::Shutdown))),
        (
            "request_get_scene",
            Box::new(request(12, Command::GetScene { first: 0 })),
        ),
        (
            "request_get_mesh",
            Box::new(request(13, Command::GetMesh { mesh: 0, chunk: 0 })),
        ),
        (
            "request_get_roadmap",
            Box::new(request(
                14,
                Command::GetRoadmap {
                    first_node: 1_870,
                    first_edge: 1_898,
                },
            )),
        ),
        (
            "reply_get_roadmap",
            Box::new(Reply::ok(
                14,
                Response::GetRoadmap(Box::new(roadmap_page())),
            )),
        ),
        (
            "reply_get_scene",
            Box::new(Reply::ok(12, Response::GetScene(Box::new(scene_info())))),
        ),
        (
            "reply_get_mesh",
            Box::new(Reply::ok(13, Response::GetMesh(mesh_chunk()))),
        ),
        (
            "reply_hello",
            Box::new(Reply::ok(
                1,
                Response::Hello(HelloInfo {
                    protocol: PROTOCOL_VERSION,
                    server: "hrrtcd 0.1.0".into(),
                    scene: Some("wall_hole".into()),
                }),
            )),
        ),
        ("reply_ok", Box::new(Reply::ok(5, Response::Start))),
        (
            "reply_get_params",
            Box::new(Reply::ok(11, Response::GetParams(param_values()))),
        ),
        (
            "reply_get_status",
            Box::new(Reply::ok(8, Response::GetStatus(Box::new(status())))),
        ),
        (
            "reply_get_path",
            Box::new(Reply::ok(9, Response::GetPath(path()))),
        ),
        (
            "reply_error",
            Box::new(Reply::error(
                Some(9),
                ErrorCode::NoPath,
                "no solution yet: start and goal are not connected",
            )),
        ),
        ("reply_error_bad_version", Box::new(bad_version)),
        ("reply_error_unreadable", Box::new(unreadable)),
    ]
}

/// The page of `get_roadmap` that holds what [`roadmap_delta`] carried: the
/// totals are those of that delta, the 41st of generation 3.
pub fn roadmap_page() -> RoadmapPage {
    let d = roadmap_delta();
    RoadmapPage {
        generation: d.generation,
        delta_seq: Some(d.seq),
        nodes_total: d.first_node + d.nodes.len() as u64,
        edges_total: d.first_edge.unwrap_or(0) + d.edges.len() as u64,
        first_node: d.first_node,
        first_edge: d.first_edge.unwrap_or(0),
        nodes: d.nodes,
        sources: d.sources,
        edges: d.edges,
    }
}

/// `wall_hole` as `get_scene` sends it, with a mesh obstacle added: a wall
/// of two boxes around the hole and a tetrahedron on the floor.
pub fn scene_info() -> SceneInfo {
    SceneInfo {
        name: "wall_hole".into(),
        description: "a cube through a square hole in a wall".into(),
        bounds: Bounds {
            min: [-0.5, -0.5, -0.3],
            max: [0.5, 0.5, 0.5],
        },
        resolution: 0.005,
        start: Pose::new([-0.35, -0.25, -0.2], Pose::IDENTITY.orientation),
        goal: Pose::new([0.35, 0.25, 0.25], QUARTER_TURN),
        part: Shape::Box {
            size: [0.1, 0.1, 0.1],
        },
        obstacles_total: 3,
        first: 0,
        obstacles: vec![
            SceneObstacle {
                name: "wall below the hole".into(),
                pose: Pose::new([0.0, 0.0, -0.125], Pose::IDENTITY.orientation),
                shape: Shape::Box {
                    size: [0.05, 1.0, 0.35],
                },
            },
            SceneObstacle {
                name: "wall above the hole".into(),
                pose: Pose::new([0.0, 0.0, 0.375], Pose::IDENTITY.orientation),
                shape: Shape::Box {
                    size: [0.05, 1.0, 0.25],
                },
            },
            SceneObstacle {
                name: "tetrahedron".into(),
                pose: Pose::new([0.3, -0.3, -0.3], TURNED),
                shape: Shape::Mesh {
                    mesh: 0,
                    triangles: 4,
                    chunks: 1,
                },
            },
        ],
        generation: 3,
    }
}

/// The tetrahedron of [`scene_info`], whole in one chunk (coordinates a
/// float 32 holds exactly, so the JSON twin reads the same).
pub fn mesh_chunk() -> MeshChunk {
    MeshChunk {
        mesh: 0,
        chunk: 0,
        chunks: 1,
        positions: vec![
            0.0, 0.0, 0.0, 0.125, 0.0, 0.0, 0.0, 0.125, 0.0, 0.0, 0.0, 0.125,
        ],
        indices: vec![0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3],
    }
}

/// The project's one seeded random source (xoshiro256++, `hrrtc_core::rng`),
/// so a failing input reproduces from its seed.
pub use hrrtc_core::rng::Rng;

/// `len` pseudo-random bytes from `rng`.
pub fn bytes(rng: &mut Rng, len: usize) -> Vec<u8> {
    (0..len).map(|_| rng.next_u64() as u8).collect()
}
