//! `get_scene` and `get_mesh` give a front end the scene the planner plans
//! in: every obstacle in order over as many pages as it takes, and every
//! mesh triangle for triangle, each reply inside the 64 KiB frame.

mod common;

use common::Control;
use hrrtc_core::scene::Scene;
use hrrtc_proto::{Command, ErrorCode, MeshChunk, Response, SceneInfo, SceneObstacle, Shape};

fn scene_pages(control: &mut Control) -> (SceneInfo, Vec<SceneObstacle>) {
    let mut all = Vec::new();
    let mut first_page = None;
    loop {
        let Response::GetScene(page) = control.ok(Command::GetScene {
            first: all.len() as u64,
        }) else {
            panic!("not a scene")
        };
        assert_eq!(page.first, all.len() as u64);
        all.extend(page.obstacles.iter().cloned());
        let done = all.len() as u64 == page.obstacles_total;
        assert!(
            done || !page.obstacles.is_empty(),
            "a page with no obstacle"
        );
        first_page.get_or_insert(*page);
        if done {
            return (first_page.unwrap(), all);
        }
    }
}

fn mesh(control: &mut Control, mesh: u64) -> Vec<[[f32; 3]; 3]> {
    let mut triangles = Vec::new();
    let mut chunk = 0;
    loop {
        let Response::GetMesh(c) = control.ok(Command::GetMesh { mesh, chunk }) else {
            panic!("not a mesh chunk")
        };
        let MeshChunk {
            positions,
            indices,
            chunks,
            ..
        } = c;
        let vertex = |i: u32| {
            let i = 3 * i as usize;
            [positions[i], positions[i + 1], positions[i + 2]]
        };
        for t in indices.chunks(3) {
            triangles.push([vertex(t[0]), vertex(t[1]), vertex(t[2])]);
        }
        chunk += 1;
        if chunk == chunks {
            return triangles;
        }
    }
}

fn triangles_of(vertices: &[hrrtc_core::na::Point3<f32>], tris: &[[u32; 3]]) -> Vec<[[f32; 3]; 3]> {
    tris.iter()
        .map(|t| t.map(|i| vertices[i as usize]).map(|p| [p.x, p.y, p.z]))
        .collect()
}

#[test]
fn the_meshes_of_a_mesh_scene_arrive_triangle_for_triangle() {
    common::logs();
    let daemon = common::start(Some("peg_in_hole"), false);
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);
    let (info, obstacles) = scene_pages(&mut control);
    let scene = Scene::load(common::scene("peg_in_hole")).unwrap();
    assert_eq!(info.name, scene.name);
    assert_eq!(obstacles.len(), scene.world.obstacles.len());

    let Shape::Mesh {
        mesh: part_mesh,
        triangles,
        chunks,
    } = info.part
    else {
        panic!("the peg is a mesh: {:?}", info.part)
    };
    assert_eq!(triangles, 2560);
    assert_eq!(chunks, 3, "2560 triangles in chunks of 1024");
    let part = mesh(&mut control, part_mesh);
    assert_eq!(
        part,
        triangles_of(&scene.part_mesh.vertices, &scene.part_mesh.triangles)
    );

    let mut meshes_seen = 0;
    for (wire, o) in obstacles.iter().zip(&scene.world.obstacles) {
        assert_eq!(wire.name, o.name);
        let p = o.pose.translation.vector;
        for k in 0..3 {
            assert!((wire.pose.position[k] - f64::from(p[k])).abs() < 1e-6);
        }
        match wire.shape {
            Shape::Box { size } => {
                let h = o.solid.shape.as_cuboid().unwrap().half_extents;
                assert!((size[0] - 2.0 * f64::from(h.x)).abs() < 1e-6);
            }
            Shape::Mesh { mesh: m, .. } => {
                let t = o.solid.shape.as_trimesh().unwrap();
                assert_eq!(
                    mesh(&mut control, m),
                    triangles_of(t.vertices(), t.indices())
                );
                meshes_seen += 1;
            }
        }
    }
    assert!(meshes_seen >= 1, "peg_in_hole's block is a mesh");

    for (command, code) in [
        (
            Command::GetMesh { mesh: 99, chunk: 0 },
            ErrorCode::InvalidParam,
        ),
        (
            Command::GetMesh {
                mesh: part_mesh,
                chunk: 3,
            },
            ErrorCode::InvalidParam,
        ),
        (Command::GetScene { first: 1000 }, ErrorCode::InvalidParam),
    ] {
        let e = control.request(command.clone()).outcome.unwrap_err();
        assert_eq!(e.code, code, "{command:?}: {}", e.message);
    }
    daemon.stop();
}

#[test]
fn thousands_of_obstacles_come_in_pages_that_fit_the_frame() {
    common::logs();
    let dir = common::scratch("get-scene-pages");
    let mut toml = String::from(
        "name = \"many\"\npart = { box = [0.01, 0.01, 0.01] }\n\
         bounds = { min = [-1, -1, -1], max = [1, 1, 1] }\n\
         start = { position = [-0.9, -0.9, -0.9] }\ngoal = { position = [0.9, 0.9, 0.9] }\n",
    );
    let n = 3000;
    for i in 0..n {
        let x = -0.5 + (i % 50) as f64 * 0.02;
        let y = -0.5 + (i / 50) as f64 * 0.015;
        toml.push_str(&format!(
            "[[obstacles]]\nname = \"{i:04} {}\"\nbox = [0.005, 0.005, 0.005]\nposition = [{x}, {y}, 0.0]\n",
            "a long obstacle name ".repeat(8)
        ));
    }
    std::fs::write(dir.join("many.toml"), toml).unwrap();
    let mut config = common::config(None, false);
    config.scene = Some(dir.join("many.toml"));
    let daemon = hrrtcd::Daemon::start(config).unwrap();
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);

    let mut pages = 0;
    let mut first = 0u64;
    let mut names = Vec::new();
    while first < n {
        let Response::GetScene(page) = control.ok(Command::GetScene { first }) else {
            panic!()
        };
        first += page.obstacles.len() as u64;
        names.extend(page.obstacles.iter().map(|o| o.name.clone()));
        pages += 1;
    }
    assert!(pages > 5, "{pages} pages for {n} obstacles with long names");
    assert_eq!(names.len(), n as usize);
    for (i, name) in names.iter().enumerate() {
        assert!(name.starts_with(&format!("{i:04} ")), "{i}: {name}");
        assert!(name.chars().count() <= 200);
    }
    daemon.stop();
}

#[test]
fn get_scene_without_a_scene_says_so() {
    let daemon = common::start(None, false);
    let ctx = zmq::Context::new();
    let mut control = Control::new(&ctx, &daemon.endpoints().control);
    for command in [
        Command::GetScene { first: 0 },
        Command::GetMesh { mesh: 0, chunk: 0 },
    ] {
        let e = control.request(command).outcome.unwrap_err();
        assert_eq!(e.code, ErrorCode::NoScene);
    }
    daemon.stop();
}
