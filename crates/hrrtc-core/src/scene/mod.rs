//! Scenes: the moving part, the static obstacles, the workspace bounds, the
//! planning query (start, goal) and an operator route, read from a TOML file
//! whose format `scenes/README.md` documents.

mod error;
mod file;
mod passage;

use std::path::{Path, PathBuf};

pub use error::SceneError;
use file::{PoseRecord, SceneFile, ShapeRecord};
pub use passage::{Passage, PassageProgress};

use crate::geometry::collision::{CollisionWorld, Obstacle, Solid};
use crate::geometry::mesh::Mesh;
use crate::na::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use crate::space::ConfigSpace;
use crate::{Config, Real};

/// How far a quaternion's norm may be from 1 before it is refused rather
/// than normalised (written-out quaternions carry a few digits only).
const UNIT_TOLERANCE: Real = 1.0e-3;

/// Largest coordinate accepted anywhere in a scene (metres): hrrtc plans for
/// parts and workcells, and f32 keeps sub-micrometre steps up to here.
pub const MAX_COORDINATE: Real = 1.0e4;

/// A loaded, validated scene.
#[derive(Clone)]
pub struct Scene {
    pub name: String,
    pub description: String,
    /// The file it came from, when it came from one.
    pub source: Option<PathBuf>,
    pub world: CollisionWorld,
    /// The part's triangles in its own frame (the frame whose pose is the
    /// configuration); kept for the distance field, drawing and export.
    pub part_mesh: Mesh,
    pub space: ConfigSpace,
    pub start: Config,
    pub goal: Config,
    pub route: Vec<Config>,
    /// The openings on the way from start to goal, in order (for
    /// experiments; planning ignores them).
    pub passages: Vec<Passage>,
    pub resolution: Option<Real>,
    pub range: Option<Real>,
    /// The mesh files the scene loaded (the part's first), as opened: what
    /// a digest of the scene must cover beside its own file.
    pub meshes: Vec<PathBuf>,
}

/// The most obstacles a scene may have (a million took 2.7 GB to load).
pub const MAX_OBSTACLES: usize = 10_000;

impl Scene {
    /// Reads and validates a scene file; mesh paths are relative to it.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        let path = path.as_ref();
        let (text, base) = Scene::read(path)?;
        let mut scene = Scene::from_toml(&text, &base, path)?;
        scene.source = Some(path.to_owned());
        Ok(scene)
    }

    /// [`Scene::load`] for a scene a remote peer names: every mesh the scene
    /// loads must be a file inside `root` (one outside is refused before it
    /// is read), and errors name files relative to `root`. A reply then
    /// shows neither the daemon's directories nor a word quoted from a file
    /// outside them (a mesh line that is not a number is quoted, for the
    /// scene's author). The scene file itself is the caller's to confine.
    pub fn load_within(path: &Path, root: &Path) -> Result<Scene, SceneError> {
        let confined = || -> Result<Scene, SceneError> {
            let root = root.canonicalize().map_err(|cause| SceneError::Io {
                path: root.to_owned(),
                cause,
            })?;
            let (text, base) = Scene::read(path)?;
            let file = parse(&text, path)?;
            let mut scene = Loader {
                base: &base,
                label: path,
                root: Some(&root),
            }
            .scene(file)?;
            scene.source = Some(path.to_owned());
            Ok(scene)
        };
        confined().map_err(|e| e.relative_to(root))
    }

    fn read(path: &Path) -> Result<(String, PathBuf), SceneError> {
        let io = |cause| SceneError::Io {
            path: path.to_owned(),
            cause,
        };
        let bytes = crate::files::read_regular(path, crate::files::MAX_SCENE_BYTES).map_err(io)?;
        let text = String::from_utf8(bytes).map_err(|_| {
            io(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "not UTF-8 text",
            ))
        })?;
        Ok((text, path.parent().unwrap_or(Path::new(".")).to_owned()))
    }

    /// Parses scene text; `base` resolves mesh paths, `label` names the
    /// scene in errors.
    pub fn from_toml(text: &str, base: &Path, label: &Path) -> Result<Scene, SceneError> {
        Loader {
            base,
            label,
            root: None,
        }
        .scene(parse(text, label)?)
    }

    /// The obstacle the part collides with at `q`, if any.
    pub fn collision_at(&self, q: &Config) -> Option<&Obstacle> {
        self.world
            .first_collision(q)
            .map(|i| &self.world.obstacles[i])
    }
}

fn parse(text: &str, label: &Path) -> Result<SceneFile, SceneError> {
    toml::from_str(text).map_err(|e| SceneError::Toml {
        path: label.to_owned(),
        message: one_line(text, &e),
    })
}

struct Loader<'a> {
    base: &'a Path,
    label: &'a Path,
    /// Where every mesh must be, for a scene a remote peer named.
    root: Option<&'a Path>,
}

impl Loader<'_> {
    fn invalid(&self, what: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            path: self.label.to_owned(),
            what: what.into(),
            message: message.into(),
        }
    }

    fn scene(&self, f: SceneFile) -> Result<Scene, SceneError> {
        let (part, part_mesh) = self.shape("part", &f.part)?;
        let radius = part_mesh.radius_about_origin();

        if f.obstacles.len() > MAX_OBSTACLES {
            return Err(self.invalid(
                "obstacles",
                format!(
                    "{} obstacles, more than the {MAX_OBSTACLES} a scene may have",
                    f.obstacles.len()
                ),
            ));
        }
        let mut obstacles = Vec::with_capacity(f.obstacles.len());
        for (i, o) in f.obstacles.iter().enumerate() {
            let name = o
                .name
                .clone()
                .unwrap_or_else(|| format!("obstacle {}", i + 1));
            let (solid, _) = self.shape(&name, &o.shape)?;
            let pose = self.pose(
                &name,
                &PoseRecord {
                    position: o.position,
                    orientation: o.orientation,
                },
            )?;
            obstacles.push(Obstacle::new(name, solid, pose));
        }

        let (min, max) = (f.bounds.min, f.bounds.max);
        let sane = |v: Real| v.is_finite() && v.abs() <= MAX_COORDINATE;
        if !(0..3).all(|k| sane(min[k]) && sane(max[k]) && min[k] < max[k]) {
            return Err(self.invalid(
                "bounds",
                format!("need min < max on every axis, within ±{MAX_COORDINATE} m"),
            ));
        }
        let space = ConfigSpace::new(Point3::from(min), Point3::from(max), radius);

        for (what, v) in [("resolution", f.resolution), ("range", f.range)] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.invalid(what, format!("must be a positive length, got {v}")));
                }
            }
        }

        let scene = Scene {
            name: f.name.clone().unwrap_or_else(|| {
                self.label
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "scene".into())
            }),
            description: f.description.clone(),
            source: None,
            world: CollisionWorld::new(part, obstacles),
            part_mesh,
            start: self.pose("start", &f.start)?,
            goal: self.pose("goal", &f.goal)?,
            route: f
                .route
                .iter()
                .enumerate()
                .map(|(i, r)| self.pose(format!("route pose {}", i + 1), r))
                .collect::<Result<_, _>>()?,
            passages: self.passages(&f)?,
            space,
            resolution: f.resolution,
            range: f.range,
            meshes: std::iter::once(&f.part)
                .chain(f.obstacles.iter().map(|o| &o.shape))
                .filter_map(|s| s.mesh.as_ref().map(|m| self.base.join(m)))
                .collect(),
        };
        for (which, q) in [("start", &scene.start), ("goal", &scene.goal)] {
            if !scene.space.contains(q) {
                return Err(SceneError::OutOfBounds {
                    path: self.label.to_owned(),
                    which,
                    min,
                    max,
                });
            }
            if let Some(o) = scene.collision_at(q) {
                return Err(SceneError::InCollision {
                    path: self.label.to_owned(),
                    which,
                    obstacle: o.name.clone(),
                });
            }
        }
        // The simulated operators follow the route with the arm, which
        // works inside the bounds: a pose outside is a slip of the author.
        if let Some(i) = scene.route.iter().position(|q| !scene.space.contains(q)) {
            return Err(self.invalid(
                format!("route pose {}", i + 1),
                format!("outside the bounds {min:?} .. {max:?}"),
            ));
        }
        Ok(scene)
    }

    fn passages(&self, f: &SceneFile) -> Result<Vec<Passage>, SceneError> {
        if f.passages.len() > MAX_OBSTACLES {
            return Err(self.invalid(
                "passages",
                format!("more than the {MAX_OBSTACLES} a scene may have"),
            ));
        }
        f.passages
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let name = r
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("passage {}", i + 1));
                if !r
                    .cuboid
                    .iter()
                    .all(|s| s.is_finite() && *s > 0.0 && *s <= 2.0 * MAX_COORDINATE)
                {
                    return Err(self.invalid(
                        &name,
                        format!("box edges must be positive lengths, got {:?}", r.cuboid),
                    ));
                }
                let pose = self.pose(
                    &name,
                    &PoseRecord {
                        position: r.position,
                        orientation: r.orientation,
                    },
                )?;
                Ok(Passage {
                    name,
                    pose,
                    half_extents: Vector3::from(r.cuboid) / 2.0,
                })
            })
            .collect()
    }

    fn shape(&self, what: &str, s: &ShapeRecord) -> Result<(Solid, Mesh), SceneError> {
        match (&s.mesh, s.cuboid) {
            (Some(file), None) => {
                let scale = s.scale.unwrap_or(1.0);
                if !(scale.is_finite() && scale > 0.0) {
                    return Err(self.invalid(what, format!("scale must be positive, got {scale}")));
                }
                let inside = |root: &Path| {
                    self.base
                        .join(file)
                        .canonicalize()
                        .is_ok_and(|real| real.starts_with(root) && real.is_file())
                };
                if self.root.is_some_and(|root| !inside(root)) {
                    return Err(self.invalid(
                        what,
                        format!("mesh '{file}' is not a file inside the scene directory"),
                    ));
                }
                let mut mesh =
                    Mesh::load(&self.base.join(file), scale).map_err(|cause| SceneError::Mesh {
                        path: self.label.to_owned(),
                        cause,
                    })?;
                let solid = Solid::mesh(&mut mesh);
                let (scene, triangles) = (self.label.display(), mesh.triangles.len());
                if solid.solidity.is_solid() {
                    tracing::info!(%scene, shape = what, mesh = file, triangles, "{}", solid.solidity);
                } else {
                    tracing::warn!(%scene, shape = what, mesh = file, triangles, "{}", solid.solidity);
                }
                Ok((solid, mesh))
            }
            (None, Some(size)) => {
                if !size.iter().all(|s| s.is_finite() && *s > 0.0) {
                    return Err(
                        self.invalid(what, format!("box edges must be positive, got {size:?}"))
                    );
                }
                if s.scale.is_some() {
                    return Err(
                        self.invalid(what, "scale applies to meshes; give the box in metres")
                    );
                }
                Ok((Solid::cuboid(size), Mesh::cuboid(size)))
            }
            (Some(_), Some(_)) => Err(self.invalid(what, "give either mesh or box, not both")),
            (None, None) => {
                Err(self.invalid(what, "needs a shape: mesh = \"file\" or box = [x, y, z]"))
            }
        }
    }

    fn pose(&self, what: impl Into<String>, r: &PoseRecord) -> Result<Isometry3<Real>, SceneError> {
        let what = what.into();
        if !r
            .position
            .iter()
            .all(|c| c.is_finite() && c.abs() <= MAX_COORDINATE)
        {
            return Err(self.invalid(
                what,
                format!("position {:?} has a NaN, infinite or larger than {MAX_COORDINATE} m coordinate", r.position),
            ));
        }
        let rotation =
            unit_quaternion(r.orientation).map_err(|e| self.invalid(what, e.to_string()))?;
        Ok(Isometry3::from_parts(
            Translation3::from(r.position),
            rotation,
        ))
    }
}

/// A TOML error on one line, without the offending text (a scene path may
/// name any file; its content is not repeated back).
fn one_line(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            // An error at the end of the file belongs to its last line.
            let mut start = span.start.min(text.len());
            if start == text.len() && text.ends_with('\n') {
                start -= 1;
            }
            let before = &text[..start];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

/// An orientation that is not a unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("orientation {xyzw:?} has norm {norm}; a unit quaternion [x, y, z, w] is required")]
pub struct NotUnitQuaternion {
    pub xyzw: [Real; 4],
    pub norm: Real,
}

/// Reads `[x, y, z, w]` as a unit quaternion, normalising small rounding
/// errors and refusing anything further from unit length.
pub fn unit_quaternion(xyzw: [Real; 4]) -> Result<UnitQuaternion<Real>, NotUnitQuaternion> {
    let [x, y, z, w] = xyzw;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > UNIT_TOLERANCE {
        return Err(NotUnitQuaternion { xyzw, norm });
    }
    Ok(UnitQuaternion::new_normalize(q))
}
