//! A loaded scene with what the threads need of it: the contact detector
//! the operator thread uses, the bounds the device thread checks positions
//! against, and the file's digest that a checkpoint records, so that it is
//! resumed on the same scene. The scene in effect is published by the
//! planner thread, which alone swaps it in (after its own checks), through
//! a `watch` whose receivers the other threads hold.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use hrrtc_core::contact::{ContactDetector, DEFAULT_CONTACT_THRESHOLD};
use hrrtc_core::planner::{PlannerBase, PlannerError, Problem};
use hrrtc_core::scene::Scene;
use tokio::sync::watch;

use crate::params::PlannerParams;

/// The scene in effect, as the threads that read it hold it.
pub type SceneSlot = watch::Receiver<Option<Arc<SceneCtx>>>;

pub struct SceneCtx {
    pub scene: Arc<Scene>,
    pub detector: ContactDetector,
    /// The file the scene was read from, and the digest of its bytes.
    pub path: PathBuf,
    pub digest: u64,
}

impl SceneCtx {
    pub fn new(scene: Scene, path: &Path) -> Self {
        let detector = ContactDetector::new(&scene.world, DEFAULT_CONTACT_THRESHOLD);
        SceneCtx {
            detector,
            path: path.to_owned(),
            // Unreadable now (moved since it was read): no checkpoint can
            // match it, which is what a resume should see.
            digest: scene_digest(path, &scene.meshes).unwrap_or(0),
            scene: Arc::new(scene),
        }
    }

    /// Whether a device position is so far outside the scene that it cannot
    /// be the part: more than the bounds' diagonal away from the bounds box.
    pub fn far_outside(&self, p: &[f64; 3]) -> bool {
        let space = &self.scene.space;
        let margin = space.extent() as f64;
        (0..3).any(|i| p[i] < space.min[i] as f64 - margin || p[i] > space.max[i] as f64 + margin)
    }
}

/// The digest of the scene file at `path` and of the mesh files it loads,
/// as a checkpoint's `RunHeader::scene_digest` records it: FNV-1a 64 over
/// their bytes in turn (for a scene of boxes, the scene file's alone, as
/// before meshes were included). A mesh changed since the checkpoint was
/// written is another scene.
pub fn scene_digest(path: &Path, meshes: &[PathBuf]) -> std::io::Result<u64> {
    use hrrtc_core::files::{read_regular, MAX_MESH_BYTES, MAX_SCENE_BYTES};
    let mut digest = crate::checkpoint::fnv1a(&read_regular(path, MAX_SCENE_BYTES)?);
    for mesh in meshes {
        digest = crate::checkpoint::fnv1a_from(digest, &read_regular(mesh, MAX_MESH_BYTES)?);
    }
    Ok(digest)
}

/// The planner's own checks of a scene's start and goal with `params` (a
/// start within δ/2 of an obstacle, say), made before the scene is used.
pub fn planner_check(scene: &Scene, params: &PlannerParams) -> Result<(), PlannerError> {
    PlannerBase::new(Problem::of(scene), &scene.world, params.planner(scene)).map(drop)
}
