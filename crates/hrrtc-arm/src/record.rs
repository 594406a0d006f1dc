//! Recorded device trajectories: the arm writes them, the replay operator
//! reads them (a real person's session from a VR front end, or a run of the
//! arm). Two encodings of the same samples, chosen by file extension:
//!
//! - `.csv`: comment lines start with `#`; the first non-comment line is the
//!   header below, then one row per sample. Numbers are written so that they
//!   read back to the same f32/f64 bits.
//! - `.msgpack`: a MessagePack map `{format: "hrrtc-arm-trajectory",
//!   version: 1, scene, period, samples: [...]}`, each sample a map with the
//!   field names of [`Sample`].
//!
//! Units SI, scene frame, quaternions [x, y, z, w]. `t` is the time in
//! seconds (strictly increasing), `seq` the tick (0 = the initial state).
//! Replay needs only `t` and `handle`; the other columns describe the run.
//! Nothing read from a file can panic: every problem is a [`RecordError`]
//! naming the line or field.

use std::path::{Path, PathBuf};

use hrrtc_core::na::{Point3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3};
use hrrtc_core::{Config, Real};
use serde::{Deserialize, Serialize};

use crate::state::{ContactReport, DeviceState};

pub const FORMAT: &str = "hrrtc-arm-trajectory";
pub const VERSION: u32 = 1;

/// The CSV header: the order of the columns.
pub const CSV_COLUMNS: [&str; 33] = [
    "t",
    "seq",
    "handle_x",
    "handle_y",
    "handle_z",
    "handle_qx",
    "handle_qy",
    "handle_qz",
    "handle_qw",
    "proxy_x",
    "proxy_y",
    "proxy_z",
    "proxy_qx",
    "proxy_qy",
    "proxy_qz",
    "proxy_qw",
    "force_x",
    "force_y",
    "force_z",
    "torque_x",
    "torque_y",
    "torque_z",
    "contact",
    "contact_x",
    "contact_y",
    "contact_z",
    "normal_x",
    "normal_y",
    "normal_z",
    "depth",
    "dp_x",
    "dp_y",
    "dp_z",
];

/// One recorded tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    pub t: f64,
    pub seq: u64,
    /// Handle pose in the scene: x, y, z, qx, qy, qz, qw.
    pub handle: [Real; 7],
    pub proxy: [Real; 7],
    /// f_u (N) and the operator's torque (N·m).
    pub force: [Real; 3],
    pub torque: [Real; 3],
    pub contact: bool,
    pub contact_point: [Real; 3],
    pub contact_normal: [Real; 3],
    pub depth: Real,
    pub delta_p: [Real; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub format: String,
    pub version: u32,
    pub scene: String,
    /// Servo period of the recording (s).
    pub period: f64,
    pub samples: Vec<Sample>,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: unknown trajectory extension (expected .csv or .msgpack)")]
    Extension { path: PathBuf },
    #[error("{path}, line {line}: {problem}")]
    Csv {
        path: PathBuf,
        line: usize,
        problem: LineError,
    },
    #[error("{path}: not a trajectory MessagePack file: {message}")]
    Msgpack { path: PathBuf, message: String },
    #[error("{path}: sample {index}: {problem}")]
    Invalid {
        path: PathBuf,
        index: usize,
        problem: SampleError,
    },
    #[error("{path}: {problem}")]
    Header { path: PathBuf, problem: HeaderError },
}

/// What is wrong with a line of a CSV trajectory (line 0: the file).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LineError {
    #[error("period '{0}' is not a number")]
    Period(String),
    #[error("expected the header {}", CSV_COLUMNS.join(","))]
    Header,
    #[error("no header line")]
    NoHeader,
    #[error("{found} columns, expected {}", CSV_COLUMNS.len())]
    Columns { found: usize },
    #[error("column {column} ('{text}') is not a number")]
    NotANumber { column: &'static str, text: String },
    #[error("column seq ('{0}') is not a whole number")]
    Seq(String),
    #[error("column contact ('{0}') must be 0 or 1")]
    Contact(String),
}

/// What is wrong with a recorded sample.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SampleError {
    #[error("time {t} does not increase (previous {previous})")]
    Time { t: f64, previous: f64 },
    /// The handle pose, as the file's validation names it.
    #[error("handle: {0}")]
    Handle(PoseError),
    /// A pose to be replayed (the replay names no field).
    #[error(transparent)]
    Pose(PoseError),
}

/// What is wrong with a recorded pose (x, y, z, qx, qy, qz, qw).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PoseError {
    #[error("pose {0:?} has a NaN or infinite value")]
    NotFinite([Real; 7]),
    #[error("quaternion {quaternion:?} is not unit length (norm {norm})")]
    NotUnit { quaternion: [Real; 4], norm: Real },
}

/// What is wrong with a trajectory as a whole.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum HeaderError {
    #[error("format {format:?} version {version}, expected {FORMAT:?} version {VERSION}")]
    Format { format: String, version: u32 },
    #[error("period {0} is not positive")]
    Period(f64),
    #[error("no samples")]
    NoSamples,
}

fn pose(q: &Config) -> [Real; 7] {
    let t = q.translation.vector;
    let r = q.rotation.coords; // [x, y, z, w]
    [t.x, t.y, t.z, r.x, r.y, r.z, r.w]
}

fn v3(v: &Vector3<Real>) -> [Real; 3] {
    [v.x, v.y, v.z]
}

impl Sample {
    pub fn from_state(s: &DeviceState) -> Sample {
        let c = s.contact;
        Sample {
            t: s.time,
            seq: s.seq,
            handle: pose(&s.handle),
            proxy: pose(&s.proxy),
            force: v3(&s.force),
            torque: v3(&s.torque),
            contact: c.is_some(),
            contact_point: c.map_or([0.0; 3], |c| [c.point.x, c.point.y, c.point.z]),
            contact_normal: c.map_or([0.0; 3], |c| v3(&c.normal)),
            depth: c.map_or(0.0, |c| c.depth),
            delta_p: v3(&s.delta_p),
        }
    }

    /// The handle pose, checked: finite, unit quaternion (normalised when
    /// within 1e-3 of unit length).
    pub fn handle_pose(&self) -> Result<Config, PoseError> {
        to_pose(&self.handle)
    }

    pub fn proxy_pose(&self) -> Result<Config, PoseError> {
        to_pose(&self.proxy)
    }

    /// The contact as a report (the contact force is not recorded).
    pub fn contact_report(&self) -> Option<ContactReport> {
        self.contact.then(|| ContactReport {
            point: Point3::from(self.contact_point),
            normal: Unit::new_normalize(Vector3::from(self.contact_normal)),
            depth: self.depth,
            points: 0,
            force: Vector3::zeros(),
        })
    }
}

fn to_pose(a: &[Real; 7]) -> Result<Config, PoseError> {
    if !a.iter().all(|v| v.is_finite()) {
        return Err(PoseError::NotFinite(*a));
    }
    let q = Quaternion::new(a[6], a[3], a[4], a[5]);
    if (q.norm() - 1.0).abs() > 1.0e-3 {
        return Err(PoseError::NotUnit {
            quaternion: [a[3], a[4], a[5], a[6]],
            norm: q.norm(),
        });
    }
    // Already unit to f32 precision: keep the bits (a replay must reproduce
    // the run exactly); otherwise normalise.
    let rotation = if (q.norm_squared() - 1.0).abs() <= 4.0 * Real::EPSILON {
        UnitQuaternion::new_unchecked(q)
    } else {
        UnitQuaternion::new_normalize(q)
    };
    Ok(Config::from_parts(
        Translation3::new(a[0], a[1], a[2]),
        rotation,
    ))
}

impl Trajectory {
    pub fn new(scene: &str, period: f64) -> Trajectory {
        Trajectory {
            format: FORMAT.into(),
            version: VERSION,
            scene: scene.into(),
            period,
            samples: Vec::new(),
        }
    }

    pub fn push(&mut self, s: &DeviceState) {
        self.samples.push(Sample::from_state(s));
    }

    pub fn save(&self, path: &Path) -> Result<(), RecordError> {
        let io = |source| RecordError::Io {
            path: path.to_owned(),
            source,
        };
        let bytes = match extension(path)? {
            Kind::Csv => self.to_csv().into_bytes(),
            Kind::Msgpack => rmp_serde::to_vec_named(self).map_err(|e| RecordError::Msgpack {
                path: path.to_owned(),
                message: e.to_string(),
            })?,
        };
        std::fs::write(path, bytes).map_err(io)
    }

    /// Reads and validates a trajectory file.
    pub fn load(path: &Path) -> Result<Trajectory, RecordError> {
        let kind = extension(path)?;
        let bytes = std::fs::read(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            source,
        })?;
        let t = match kind {
            Kind::Csv => Trajectory::from_csv(&String::from_utf8_lossy(&bytes), path)?,
            Kind::Msgpack => {
                let t: Trajectory =
                    rmp_serde::from_slice(&bytes).map_err(|e| RecordError::Msgpack {
                        path: path.to_owned(),
                        message: e.to_string(),
                    })?;
                if t.format != FORMAT || t.version != VERSION {
                    return Err(RecordError::Header {
                        path: path.to_owned(),
                        problem: HeaderError::Format {
                            format: t.format,
                            version: t.version,
                        },
                    });
                }
                t
            }
        };
        t.validate(path)?;
        Ok(t)
    }

    fn validate(&self, path: &Path) -> Result<(), RecordError> {
        let invalid = |index, problem| RecordError::Invalid {
            path: path.to_owned(),
            index,
            problem,
        };
        let header = |problem| RecordError::Header {
            path: path.to_owned(),
            problem,
        };
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(header(HeaderError::Period(self.period)));
        }
        if self.samples.is_empty() {
            return Err(header(HeaderError::NoSamples));
        }
        let mut last = f64::NEG_INFINITY;
        for (i, s) in self.samples.iter().enumerate() {
            if !(s.t.is_finite() && s.t > last) {
                let problem = SampleError::Time {
                    t: s.t,
                    previous: last,
                };
                return Err(invalid(i, problem));
            }
            last = s.t;
            s.handle_pose()
                .map_err(|e| invalid(i, SampleError::Handle(e)))?;
        }
        Ok(())
    }

    pub fn to_csv(&self) -> String {
        let mut out = format!(
            "# {FORMAT} version {VERSION}\n# scene {}\n# period {}\n{}\n",
            self.scene.replace('\n', " "),
            self.period,
            CSV_COLUMNS.join(",")
        );
        for s in &self.samples {
            let mut row = vec![s.t.to_string(), s.seq.to_string()];
            row.extend(
                s.handle
                    .iter()
                    .chain(&s.proxy)
                    .chain(&s.force)
                    .chain(&s.torque)
                    .map(|v| v.to_string()),
            );
            row.push(u8::from(s.contact).to_string());
            row.extend(
                s.contact_point
                    .iter()
                    .chain(&s.contact_normal)
                    .map(|v| v.to_string()),
            );
            row.push(s.depth.to_string());
            row.extend(s.delta_p.iter().map(|v| v.to_string()));
            out.push_str(&row.join(","));
            out.push('\n');
        }
        out
    }

    pub fn from_csv(text: &str, path: &Path) -> Result<Trajectory, RecordError> {
        let err = |line: usize, problem| RecordError::Csv {
            path: path.to_owned(),
            line,
            problem,
        };
        let mut t = Trajectory::new("", 0.0);
        let mut header_seen = false;
        for (n, raw) in text.lines().enumerate() {
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            if let Some(comment) = line.strip_prefix('#') {
                let mut words = comment.split_whitespace();
                match words.next() {
                    Some("scene") => t.scene = words.collect::<Vec<_>>().join(" "),
                    Some("period") => {
                        let w = words.next().unwrap_or("");
                        t.period = w
                            .parse()
                            .map_err(|_| err(n + 1, LineError::Period(w.to_string())))?;
                    }
                    _ => {}
                }
                continue;
            }
            if !header_seen {
                let cols: Vec<&str> = line.split(',').map(str::trim).collect();
                if cols != CSV_COLUMNS {
                    return Err(err(n + 1, LineError::Header));
                }
                header_seen = true;
                continue;
            }
            t.samples.push(parse_row(line).map_err(|e| err(n + 1, e))?);
        }
        if !header_seen {
            return Err(err(0, LineError::NoHeader));
        }
        if t.period == 0.0 {
            // No period comment: the spacing of the first two samples.
            t.period = match t.samples.as_slice() {
                [a, b, ..] => b.t - a.t,
                _ => 1.0e-3,
            };
        }
        Ok(t)
    }
}

fn parse_row(line: &str) -> Result<Sample, LineError> {
    let cells: Vec<&str> = line.split(',').map(str::trim).collect();
    if cells.len() != CSV_COLUMNS.len() {
        return Err(LineError::Columns { found: cells.len() });
    }
    let real = |i: usize| -> Result<Real, LineError> {
        cells[i].parse::<Real>().map_err(|_| LineError::NotANumber {
            column: CSV_COLUMNS[i],
            text: cells[i].to_string(),
        })
    };
    let arr = |from: usize| -> Result<[Real; 3], LineError> {
        Ok([real(from)?, real(from + 1)?, real(from + 2)?])
    };
    let pose = |from: usize| -> Result<[Real; 7], LineError> {
        let mut p = [0.0; 7];
        for (k, slot) in p.iter_mut().enumerate() {
            *slot = real(from + k)?;
        }
        Ok(p)
    };
    Ok(Sample {
        t: cells[0].parse().map_err(|_| LineError::NotANumber {
            column: CSV_COLUMNS[0],
            text: cells[0].to_string(),
        })?,
        seq: cells[1]
            .parse()
            .map_err(|_| LineError::Seq(cells[1].to_string()))?,
        handle: pose(2)?,
        proxy: pose(9)?,
        force: arr(16)?,
        torque: arr(19)?,
        contact: match cells[22] {
            "0" => false,
            "1" => true,
            other => return Err(LineError::Contact(other.to_string())),
        },
        contact_point: arr(23)?,
        contact_normal: arr(26)?,
        depth: real(29)?,
        delta_p: arr(30)?,
    })
}

enum Kind {
    Csv,
    Msgpack,
}

fn extension(path: &Path) -> Result<Kind, RecordError> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("csv") => Ok(Kind::Csv),
        Some("msgpack") | Some("mpk") => Ok(Kind::Msgpack),
        _ => Err(RecordError::Extension {
            path: path.to_owned(),
        }),
    }
}
