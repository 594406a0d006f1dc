//! The rows of the paper's Tables I–III and of an ablation the paper lacks,
//! with the paper's own numbers beside them (section V).

use hrrtc_core::contact::EllipseParams;
use hrrtc_core::contact::{Alpha, Extensions, InteractiveSettings};
use hrrtc_core::contact::{ShooterKind, ShooterParams};

use super::lockstep::{Operator, PlannerKind};

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Table {
    #[value(name = "1")]
    One,
    #[value(name = "2")]
    Two,
    #[value(name = "3")]
    Three,
    Ablation,
    /// Contact planning on the mesh scenes (not in the paper): H-RRT-C,
    /// haptic I-RRT-C and BiRRT on peg_in_hole and ring_puzzle.
    Meshes,
    /// A quick check of the whole harness on wall_hole (not in the paper).
    Smoke,
    /// Whether the operators solve the paper's scenes without the planner:
    /// the simulated person's and the oracle's own part trajectories, and
    /// the person's device configurations alone (α = 0, no contact
    /// samples).
    #[value(name = "operator-alone")]
    OperatorAlone,
    /// The paper's claim on the simulated person: H-RRT-C (α = 0.1) with
    /// the person, with the oracle, and BiRRT alone, on both paper scenes.
    Person,
    /// The paper's comparisons with the simulated person on crossing
    /// planes: α across its range, I-RRT-C, and the 6D mouse.
    #[value(name = "person-compare")]
    PersonCompare,
    /// Issue 22's rows: H-RRT-C with the person and the oracle on both
    /// paper scenes, each of hrrtc's extensions of Algorithm 2 taken away
    /// in turn, the paper's algorithm on the sunk proxy (hrrtc before
    /// them), and the oracle runs that chose the random share in contact.
    Passage,
    /// Issue 23's rows: contact on several surfaces with the adaptive
    /// spread and α, against issue 22's one plane, with the person, and
    /// each part (and each term of the paper's ellipse) taken away in turn.
    Contact,
}

/// Who holds the device in a table's operator rows (`hrrtc bench
/// --operator`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Who {
    /// As the table says: the paper's tables use the oracle.
    Table,
    /// The simulated person in place of the oracle, on the same device.
    Person,
}

/// `rows` with the oracle replaced by the simulated person on the same
/// device (haptic arm or 6D mouse); rows without an operator, or already
/// with the person, are unchanged. Labels say so.
pub fn with_person(rows: Vec<Row>) -> Vec<Row> {
    rows.into_iter()
        .map(|mut r| {
            let person = match r.operator {
                Operator::Haptic => Some(Operator::Person),
                Operator::Mouse => Some(Operator::PersonMouse),
                _ => None,
            };
            if let Some(p) = person {
                r.operator = p;
                r.label = format!("{}, person", r.label);
            }
            r
        })
        .collect()
}

/// What the paper measured for a row: time (s), nodes, edges.
#[derive(Clone, Copy, Debug)]
pub struct Paper {
    pub time_s: f64,
    pub nodes: u64,
    pub edges: u64,
}

#[derive(Clone, Debug)]
pub struct Row {
    pub label: String,
    pub scene: &'static str,
    pub alpha: f64,
    pub planner: PlannerKind,
    pub operator: Operator,
    /// The paper's contact rule: keep the episode's first plane whatever
    /// the part touches next (hrrtc moves to the surface touched now).
    pub keep_first_plane: bool,
    /// The arm reports its sunk spring-damper proxy, as before issue 22,
    /// instead of the pose out of the surface.
    pub sunk_proxy: bool,
    pub paper: Option<Paper>,
}

fn paper(time_s: f64, nodes: u64, edges: u64) -> Option<Paper> {
    Some(Paper {
        time_s,
        nodes,
        edges,
    })
}

fn interactive(
    alpha: f64,
    shooter: ShooterKind,
    shooter_params: ShooterParams,
    ellipse: EllipseParams,
) -> PlannerKind {
    PlannerKind::Interactive(InteractiveSettings {
        // The tables' α are constants of this file, each in [0, 1].
        alpha: Alpha::new(alpha).expect("a table's α lies in [0, 1]"),
        shooter,
        shooter_params,
        ellipse,
        device_min_motion: None,
        extensions: Extensions::default(),
    })
}

pub(super) fn hrrtc(scene: &'static str, alpha: f64, p: Option<Paper>) -> Row {
    Row {
        label: "H-RRT-C".into(),
        scene,
        alpha,
        planner: interactive(
            alpha,
            ShooterKind::Hrrtc,
            ShooterParams::default(),
            EllipseParams::default(),
        ),
        operator: Operator::Haptic,
        keep_first_plane: false,
        sunk_proxy: false,
        paper: p,
    }
}

/// I-RRT-C (α = 0, the whole plane, fixed orientation) with the haptic
/// operator.
fn haptic_irrtc(scene: &'static str) -> Row {
    Row {
        label: "Haptic I-RRT-C".into(),
        scene,
        alpha: 0.0,
        planner: interactive(
            0.0,
            ShooterKind::Irrtc,
            ShooterParams::default(),
            EllipseParams::default(),
        ),
        operator: Operator::Haptic,
        keep_first_plane: false,
        sunk_proxy: false,
        paper: None,
    }
}

/// Plain BiRRT, no operator: the α = 1 end of the authority scale.
fn birrt(scene: &'static str) -> Row {
    Row {
        label: "BiRRT (no operator)".into(),
        scene,
        alpha: 1.0,
        planner: PlannerKind::BiRrt,
        operator: Operator::None,
        keep_first_plane: false,
        sunk_proxy: false,
        paper: None,
    }
}

/// The operator's own trajectory, no planner.
fn alone(scene: &'static str, operator: Operator, who: &str) -> Row {
    Row {
        label: format!("{scene}: {who} alone (trajectory)"),
        scene,
        alpha: 0.0,
        planner: PlannerKind::Trajectory,
        operator,
        keep_first_plane: false,
        sunk_proxy: false,
        paper: None,
    }
}

/// The rows of `table`, in the order they are printed.
pub fn rows(table: Table) -> Vec<Row> {
    match table {
        Table::One => table_one(),
        Table::Two => table_two(),
        Table::Three => table_three(),
        Table::Ablation => ablation(),
        Table::Meshes => meshes(),
        Table::Smoke => smoke(),
        Table::OperatorAlone => operator_alone(),
        Table::Person => person(),
        Table::PersonCompare => person_compare(),
        Table::Passage => super::passage::rows(),
        Table::Contact => super::contact::rows(),
    }
}

/// The paper's two scenes, where the operator rows run.
pub(super) const PAPER_SCENES: [&str; 2] = ["crossing_planes", "narrow_tunnels"];

/// Table I: narrow tunnels, H-RRT-C against α; α = 1 is plain BiRRT.
fn table_one() -> Vec<Row> {
    let mut r: Vec<Row> = [
        (0.0, paper(135.0, 2110, 4218)),
        (0.05, paper(60.0, 871, 1740)),
        (0.1, paper(67.0, 924, 1846)),
        (0.2, paper(27.0, 536, 1070)),
        (0.5, paper(33.0, 661, 1320)),
        (0.8, paper(28.0, 671, 1340)),
        (0.95, paper(38.0, 669, 1336)),
    ]
    .into_iter()
    .map(|(a, p)| hrrtc("narrow_tunnels", a, p))
    .collect();
    r.push(birrt("narrow_tunnels"));
    r
}

/// Table II: crossing planes, the earlier methods.
fn table_two() -> Vec<Row> {
    vec![
        Row {
            label: "RRT".into(),
            scene: "crossing_planes",
            alpha: 1.0,
            planner: PlannerKind::Rrt,
            operator: Operator::None,
            keep_first_plane: false,
            sunk_proxy: false,
            paper: paper(8037.0, 6919, 13836),
        },
        Row {
            label: "I-RRT-C (6D mouse)".into(),
            operator: Operator::Mouse,
            paper: paper(25.0, 961, 1920),
            ..haptic_irrtc("crossing_planes")
        },
        Row {
            paper: paper(17.0, 1105, 2202),
            ..haptic_irrtc("crossing_planes")
        },
    ]
}

/// Table III: crossing planes, H-RRT-C against α.
fn table_three() -> Vec<Row> {
    [
        (0.0, paper(15.0, 484, 966)),
        (0.005, paper(18.0, 778, 1548)),
        (0.01, paper(10.0, 669, 1336)),
        (0.1, paper(12.0, 862, 1722)),
        (0.3, paper(20.0, 926, 1850)),
        (0.6, paper(21.0, 954, 1897)),
        (0.9, paper(39.0, 1262, 2522)),
    ]
    .into_iter()
    .map(|(a, p)| hrrtc("crossing_planes", a, p))
    .collect()
}

/// The ablation: each term of the ellipse removed in turn, the orientation
/// in contact fixed (I-RRT-C's rule), and the paper's contact plane kept for
/// a whole episode, on crossing planes at α = 0.1; the last on narrow
/// tunnels too, where it matters most.
fn ablation() -> Vec<Row> {
    let alpha = 0.1;
    let base = ShooterParams::default();
    let with = |label: &str, e: EllipseParams, fixed: bool| Row {
        label: label.into(),
        scene: "crossing_planes",
        alpha,
        planner: interactive(
            alpha,
            ShooterKind::Hrrtc,
            ShooterParams {
                fixed_orientation: fixed,
                ..base
            },
            e,
        ),
        operator: Operator::Haptic,
        keep_first_plane: false,
        sunk_proxy: false,
        paper: None,
    };
    let e = EllipseParams::default();
    vec![
        with("H-RRT-C (all terms)", e, false),
        with(
            "without the force term",
            EllipseParams {
                use_force: false,
                ..e
            },
            false,
        ),
        with(
            "without the φ term",
            EllipseParams {
                use_phi: false,
                ..e
            },
            false,
        ),
        with(
            "without the θ term",
            EllipseParams {
                use_theta: false,
                ..e
            },
            false,
        ),
        with("fixed orientation in contact", e, true),
        Row {
            label: "Haptic I-RRT-C".into(),
            scene: "crossing_planes",
            alpha,
            planner: interactive(alpha, ShooterKind::Irrtc, base, EllipseParams::default()),
            operator: Operator::Haptic,
            keep_first_plane: false,
            sunk_proxy: false,
            paper: None,
        },
        Row {
            label: "keeping the first contact plane (the paper's rule)".into(),
            keep_first_plane: true,
            sunk_proxy: false,
            ..with("", e, false)
        },
        Row {
            label: "narrow tunnels: H-RRT-C".into(),
            scene: "narrow_tunnels",
            ..with("", e, false)
        },
        Row {
            label: "narrow tunnels: keeping the first contact plane".into(),
            scene: "narrow_tunnels",
            keep_first_plane: true,
            sunk_proxy: false,
            ..with("", e, false)
        },
    ]
}

/// Contact planning on the mesh scenes: H-RRT-C, haptic I-RRT-C and BiRRT.
fn meshes() -> Vec<Row> {
    ["peg_in_hole", "ring_puzzle"]
        .into_iter()
        .flat_map(|scene| {
            [hrrtc(scene, 0.1, None), haptic_irrtc(scene), birrt(scene)].map(|mut r| {
                r.label = format!("{scene}: {}", r.label);
                r
            })
        })
        .collect()
}

/// A quick check of the whole harness on wall_hole.
fn smoke() -> Vec<Row> {
    vec![
        hrrtc("wall_hole", 0.0, None),
        hrrtc("wall_hole", 0.5, None),
        birrt("wall_hole"),
    ]
}

/// The operators without the planner: the person's, the person's on the 6D
/// mouse and the oracle's own trajectories, and the person's device
/// configurations alone (α = 0, no contact samples).
fn operator_alone() -> Vec<Row> {
    PAPER_SCENES
        .into_iter()
        .flat_map(|scene| {
            [
                alone(scene, Operator::Person, "person"),
                alone(scene, Operator::PersonMouse, "person on the 6D mouse"),
                alone(scene, Operator::Haptic, "oracle"),
                Row {
                    label: format!(
                        "{scene}: person's device configurations (α = 0, no contact samples)"
                    ),
                    scene,
                    alpha: 0.0,
                    planner: interactive(
                        0.0,
                        ShooterKind::None,
                        ShooterParams::default(),
                        EllipseParams::default(),
                    ),
                    operator: Operator::Person,
                    keep_first_plane: false,
                    sunk_proxy: false,
                    paper: None,
                },
            ]
        })
        .collect()
}

/// The paper's claim on the simulated person: H-RRT-C (α = 0.1) with the
/// person, with the oracle, and BiRRT alone, on both paper scenes.
fn person() -> Vec<Row> {
    PAPER_SCENES
        .into_iter()
        .flat_map(|scene| {
            let mut person = hrrtc(scene, 0.1, None);
            person.label = format!("{scene}: H-RRT-C, person");
            person.operator = Operator::Person;
            let mut oracle = hrrtc(scene, 0.1, None);
            oracle.label = format!("{scene}: H-RRT-C, oracle");
            let mut alone = birrt(scene);
            alone.label = format!("{scene}: BiRRT (no operator)");
            [person, oracle, alone]
        })
        .collect()
}

/// The paper's comparisons with the simulated person on crossing planes: α
/// across its range, I-RRT-C, and the 6D mouse.
fn person_compare() -> Vec<Row> {
    let scene = "crossing_planes";
    let person = |mut r: Row, label: &str, operator: Operator| {
        r.label = format!("{scene}: {label}");
        r.operator = operator;
        r
    };
    let mut rows: Vec<Row> = [0.0, 0.1, 0.5, 0.9]
        .into_iter()
        .map(|a| {
            person(
                hrrtc(scene, a, None),
                &format!("H-RRT-C α = {a}, person"),
                Operator::Person,
            )
        })
        .collect();
    rows.push(person(
        haptic_irrtc(scene),
        "I-RRT-C, person",
        Operator::Person,
    ));
    rows.push(person(
        haptic_irrtc(scene),
        "I-RRT-C, person on the 6D mouse",
        Operator::PersonMouse,
    ));
    rows.push(person(
        hrrtc(scene, 0.1, None),
        "H-RRT-C α = 0.1, person on the 6D mouse",
        Operator::PersonMouse,
    ));
    rows
}
