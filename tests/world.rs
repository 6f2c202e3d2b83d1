//! The robot and the apartments, compiled and simulated in MuJoCo.

use std::sync::Arc;

use m3::mujoco::{Data, Model, ObjKind};
use m3::robot::{BasePose, Robot, RobotDescription, RobotModel};
use m3::scene::{Apartment, MACRO_LAYOUTS, MICRO_VARIATIONS, NavGrid};

fn fetch() -> RobotModel {
    RobotModel::fetch().expect("the Fetch loads")
}

#[test]
fn the_fetch_compiled_into_the_library_is_the_one_in_the_repository() {
    let compiled = RobotDescription::fetch().unwrap();
    let read = RobotDescription::load(std::path::Path::new("configs/robots/fetch.toml")).unwrap();
    assert_eq!(format!("{:?}", compiled.spec), format!("{:?}", read.spec));
    assert_eq!(format!("{:?}", compiled.urdf), format!("{:?}", read.urdf));
}

fn compiled(apartment: &Apartment, robot: &RobotModel) -> (Arc<Model>, Data, Robot) {
    let xml = apartment
        .mjcf(Some((robot, apartment.default_robot_start())), Vec::new())
        .unwrap();
    let model = Arc::new(Model::from_xml_string(&xml).unwrap());
    let handle = Robot::bind(&model, robot).unwrap();
    let mut data = Data::new(&model).unwrap();
    handle.reset_to_rest(&mut data).unwrap();
    (model, data, handle)
}

#[test]
fn all_105_scenes_compile_and_stay_still_for_two_seconds() {
    let robot = fetch();
    for macro_id in 0..MACRO_LAYOUTS {
        for micro_id in 0..MICRO_VARIATIONS {
            let apartment = Apartment::new(macro_id, micro_id).unwrap();
            let (model, mut data, _) = compiled(&apartment, &robot);
            let before: Vec<_> = (0..model.nbody())
                .map(|b| data.body_pose(b).unwrap().translation.vector)
                .collect();
            for _ in 0..240 {
                let warnings = data.step().unwrap();
                assert!(
                    warnings.is_empty(),
                    "scene ({macro_id}, {micro_id}): {warnings}"
                );
            }
            for (b, start) in before.iter().enumerate() {
                let moved = (data.body_pose(b).unwrap().translation.vector - start).norm();
                let name = model.name(ObjKind::Body, b).unwrap_or("?");
                assert!(
                    moved < 0.01,
                    "scene ({macro_id}, {micro_id}): body {name} moved {moved} m"
                );
            }
            for contact in data.contacts() {
                assert!(
                    contact.distance > -0.005,
                    "scene ({macro_id}, {micro_id}): contact penetrates {} m",
                    -contact.distance
                );
            }
        }
    }
}

#[test]
fn the_same_scene_is_built_the_same_every_time_and_scenes_differ() {
    let robot = fetch();
    let a = Apartment::new(2, 7).unwrap();
    let b = Apartment::new(2, 7).unwrap();
    let start = a.default_robot_start();
    assert_eq!(
        a.mjcf(Some((&robot, start)), vec![]).unwrap(),
        b.mjcf(Some((&robot, start)), vec![]).unwrap()
    );
    let other = Apartment::new(2, 8).unwrap();
    assert_ne!(
        a.furniture, other.furniture,
        "micro variations move the small furniture"
    );
    let layout = Apartment::new(3, 7).unwrap();
    assert_ne!(
        a.placement(m3::scene::FurnitureKind::Counter),
        layout.placement(m3::scene::FurnitureKind::Counter)
    );
}

#[test]
fn unknown_scenes_and_bad_urdfs_are_clear_errors() {
    let text = Apartment::new(5, 0).unwrap_err().to_string();
    assert_eq!(
        text,
        "no scene (5, 0): macro layouts are 0–4 and micro variations 0–20"
    );
    assert!(Apartment::new(0, 21).is_err());

    let dir = std::env::temp_dir().join(format!("m3-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let spec = std::fs::read_to_string("configs/robots/fetch.toml").unwrap();
    std::fs::write(
        dir.join("broken.urdf"),
        "<robot name='x'><link name='a'></robot>",
    )
    .unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        spec.replace(
            "robots/fetch/fetch.urdf",
            &dir.join("broken.urdf").display().to_string(),
        ),
    )
    .unwrap();
    let text = RobotDescription::load(&dir.join("spec.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        text.starts_with(&format!("URDF {}: ", dir.join("broken.urdf").display())),
        "{text}"
    );
    assert!(!text.contains('\n'), "{text}");

    let urdf = std::fs::read_to_string("robots/fetch/fetch.urdf")
        .unwrap()
        .replace("elbow_flex_joint", "elbow_joint");
    std::fs::write(dir.join("renamed.urdf"), urdf).unwrap();
    std::fs::write(
        dir.join("spec.toml"),
        spec.replace(
            "robots/fetch/fetch.urdf",
            &dir.join("renamed.urdf").display().to_string(),
        ),
    )
    .unwrap();
    let text = RobotDescription::load(&dir.join("spec.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        text.ends_with("has no joint named \"elbow_flex_joint\", which the robot spec uses"),
        "{text}"
    );

    std::fs::write(
        dir.join("spec.toml"),
        spec.replace("[arm]", "[arm]\nspeed = 3"),
    )
    .unwrap();
    let text = RobotDescription::load(&dir.join("spec.toml"))
        .unwrap_err()
        .to_string();
    assert!(text.contains("unknown field `speed`"), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_arm_tracks_a_target_step_within_one_control_step_without_overshoot() {
    let robot = fetch();
    let model = Arc::new(Model::from_xml_string(&robot.standalone_mjcf().unwrap()).unwrap());
    let arm = Robot::bind(&model, &robot).unwrap();
    let mut data = Data::new(&model).unwrap();
    arm.reset_to_rest(&mut data).unwrap();
    for _ in 0..60 {
        data.step().unwrap();
    }
    let start = arm.arm_positions(&data);
    let step = 0.025;
    arm.add_to_arm_targets(&mut data, &[step; 7]);
    let mut peak = [f64::MIN; 7];
    for substep in 0..40 {
        data.step().unwrap();
        let q = arm.arm_positions(&data);
        for j in 0..7 {
            peak[j] = peak[j].max(q[j] - start[j]);
        }
        if substep == 3 {
            for j in 0..7 {
                let reached = (q[j] - start[j]) / step;
                assert!(
                    reached > 0.95,
                    "joint {j} reached {reached:.3} of the step after one control step"
                );
            }
        }
    }
    for (j, p) in peak.iter().enumerate() {
        assert!(
            p / step < 1.02,
            "joint {j} overshot to {:.4} of the step",
            p / step
        );
    }
}

#[test]
fn the_rest_pose_puts_the_end_effector_in_front_of_the_robot() {
    let robot = fetch();
    let apartment = Apartment::new(0, 0).unwrap();
    let (_, data, handle) = compiled(&apartment, &robot);
    let ee = handle.end_effector_in_base(&data).unwrap();
    // The paper's rest point is (0.5, 0, 1.0); our primitive Fetch puts it 8 cm from there.
    let paper = nalgebra::Vector3::new(0.5, 0.0, 1.0);
    assert!((ee - paper).norm() < 0.1, "end-effector at rest: {ee:?}");
    assert!((handle.base_pose(&data).unwrap().x - apartment.default_robot_start().x).abs() < 1e-9);
}

#[test]
fn the_arms_collision_box_edges_stand_off_its_joint_line_as_the_boxes_do() {
    let robot = fetch();
    let apartment = Apartment::new(0, 0).unwrap();
    let (_, data, handle) = compiled(&apartment, &robot);
    let mut line: Vec<nalgebra::Vector3<f64>> = handle.arm_joint_anchors(&data).unwrap();
    line.push(handle.end_effector(&data).unwrap().translation.vector);
    let off_line = |p: &nalgebra::Point3<f64>| {
        line.windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let t = ((p.coords - a).dot(&(b - a)) / (b - a).norm_squared().max(1e-12)).clamp(0.0, 1.0);
                (p.coords - (a + (b - a) * t)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let edges = handle.arm_box_edges(&data, 0.02).unwrap();
    // Ten links (shoulder pan to the fingers), each box's twelve edges 2 cm apart or closer.
    assert!(edges.len() > 10 * 12 * 2, "{} points", edges.len());
    let farthest = edges.iter().map(off_line).fold(0.0f64, f64::max);
    // The forearm's box reaches 0.087 m to one side and 0.052 m up of the line through its
    // joints (fetch.urdf): its corners stand 0.10 m off, beyond a 0.06 m link radius.
    assert!((0.09..0.2).contains(&farthest), "the farthest edge point stands {farthest:.3} m off the joint line");
}

#[test]
fn the_arm_speed_limit_slows_only_arm_joints_past_it() {
    let robot = fetch();
    let apartment = Apartment::new(0, 0).unwrap();
    let (model, mut data, handle) = compiled(&apartment, &robot);
    // Every dof racing, the arm's as after a jam: the arm's come back to the limit (with their
    // signs), the rest keep theirs.
    for (i, v) in data.qvel_mut().iter_mut().enumerate() {
        *v = if i % 2 == 0 { 40.0 } else { -40.0 };
    }
    let before = data.qvel().to_vec();
    handle.limit_arm_speed(&mut data);
    let arm: Vec<usize> = robot.description.spec.arm.joints.iter().map(|j| model.joint_dof_address(model.joint_id(j).unwrap()).unwrap()).collect();
    for (i, (&now, &was)) in data.qvel().iter().zip(&before).enumerate() {
        let expected = if arm.contains(&i) { was.signum() * m3::robot::MAX_ARM_SPEED } else { was };
        assert_eq!(now, expected, "dof {i}");
    }
}

#[test]
fn drawers_and_the_fridge_door_travel_their_full_range_and_stop_at_their_limits() {
    let robot = fetch();
    let apartment = Apartment::new(1, 3).unwrap();
    let (model, mut data, _) = compiled(&apartment, &robot);
    for articulation in &apartment.articulations {
        let joint = model.joint_id(&articulation.shape.joint).unwrap();
        let (qpos, dof) = (
            model.joint_qpos_address(joint).unwrap(),
            model.joint_dof_address(joint).unwrap(),
        );
        let [lower, upper] = articulation.shape.range;
        // A firm pull: 40 N on a drawer, 30 N·m (about 40 N at the handle) on the door.
        let push = if articulation.shape.name.starts_with("drawer") {
            40.0
        } else {
            30.0
        };
        for (force, limit) in [(push, upper), (-push, lower)] {
            data.qfrc_applied_mut()[dof] = force;
            let mut extreme = data.qpos()[qpos];
            for _ in 0..360 {
                data.step().unwrap();
                extreme = if force > 0.0 {
                    extreme.max(data.qpos()[qpos])
                } else {
                    extreme.min(data.qpos()[qpos])
                };
            }
            let name = &articulation.shape.name;
            assert!(
                (data.qpos()[qpos] - limit).abs() < 0.01,
                "{name} rests at {} instead of its limit {limit}",
                data.qpos()[qpos]
            );
            assert!(
                (extreme - limit).abs() < 0.02,
                "{name} went to {extreme}, past its limit {limit}"
            );
        }
        data.qfrc_applied_mut()[dof] = 0.0;
    }
}

#[test]
fn every_receptacle_has_navigable_cells_within_two_metres() {
    for macro_id in 0..MACRO_LAYOUTS {
        for micro_id in 0..MICRO_VARIATIONS {
            let apartment = Apartment::new(macro_id, micro_id).unwrap();
            assert_eq!(apartment.receptacles.len(), 12);
            for receptacle in &apartment.receptacles {
                let c = receptacle.surface_center();
                let near = apartment.grid.cells_within(c.x, c.y, 2.0);
                assert!(
                    !near.is_empty(),
                    "scene ({macro_id}, {micro_id}): {} has no free cell within 2 m",
                    receptacle.name()
                );
            }
        }
    }
}

#[test]
fn geodesic_distance_is_symmetric_and_never_below_the_straight_line() {
    use rand::{RngExt, SeedableRng};
    let apartment = Apartment::new(4, 0).unwrap();
    let grid = &apartment.grid;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let a = grid.sample(&mut rng).unwrap();
        let b = grid.sample(&mut rng).unwrap();
        let (pa, pb) = (grid.center(a), grid.center(b));
        let ab = grid.geodesic(pa, pb);
        let ba = grid.geodesic(pb, pa);
        assert!((ab - ba).abs() < 1e-9, "{ab} vs {ba}");
        let straight = (pa[0] - pb[0]).hypot(pa[1] - pb[1]);
        assert!(
            ab >= straight - 1e-9 && ab.is_finite(),
            "geodesic {ab} < straight line {straight}"
        );
        assert!(
            ab < straight * 3.0 + 2.0,
            "a connected apartment has no huge detours: {ab} vs {straight}"
        );
    }
    // A region's distance is the minimum over its cells (multi-source).
    let region = grid.cells_within(2.0, 2.0, 0.5);
    let field = grid.distances_from(&region);
    let probe = grid.sample(&mut rng).unwrap();
    let by_hand = region
        .iter()
        .map(|&c| grid.distances_from(&[c]).at(probe))
        .fold(f64::INFINITY, f64::min);
    assert!((field.at(probe) - by_hand).abs() < 1e-9);
    let _ = rng.random::<u8>();
}

#[test]
fn geodesic_distance_matches_a_hand_computed_case() {
    // 7 × 5 cells; a wall in column 3 from row 0 to row 3, open only at row 4:
    //   row 4: . . . . . . .
    //   row 3: . . . # . . .
    //   row 2: . . . # . . .
    //   row 1: . . . # . . .
    //   row 0: S . . # . . G
    let (cols, rows) = (7, 5);
    let clear: Vec<bool> = (0..rows * cols)
        .map(|i| !(i % cols == 3 && i / cols <= 3))
        .collect();
    let grid = NavGrid::from_clear_cells([0.0, 0.0], cols, rows, clear);
    let field = grid.distances_from(&[(0, 0)]);
    // From (0,0) the path must reach (2,3), step diagonally? No: (3,4) is the only gap, and the
    // diagonal (2,3)→(3,4) is refused because (3,3) is a wall, so: (0,0)→(2,2) two diagonals,
    // (2,2)→(2,4) two straight, (2,4)→(4,4) two straight, (4,4)→(6,2) two diagonals, then
    // (6,2)→(6,0) two straight: 4 diagonals and 6 straights.
    let cell = 0.05;
    let expected = 4.0 * cell * std::f64::consts::SQRT_2 + 6.0 * cell;
    assert!(
        (field.at((6, 0)) - expected).abs() < 1e-9,
        "{} vs {expected}",
        field.at((6, 0))
    );
    assert!((field.at((2, 0)) - 2.0 * cell).abs() < 1e-12);
    assert_eq!(grid.navigable_count(), rows * cols - 4);
}

#[test]
fn the_base_moves_only_onto_free_cells() {
    use m3::robot::{Footprint, move_base};
    let apartment = Apartment::new(0, 0).unwrap();
    let grid = &apartment.grid;
    let start = apartment.default_robot_start();
    assert!(grid.is_free(start.x, start.y));
    // Drive west at 1.5 m/s: the robot must stop before the west wall (x = 0), 0.3 m short.
    let mut pose = BasePose {
        yaw: std::f64::consts::PI,
        ..start
    };
    let mut blocked = false;
    for _ in 0..300 {
        let motion = move_base(pose, 1.5, 0.0, 1.0 / 30.0, grid);
        blocked |= motion.blocked;
        pose = motion.pose;
        assert!(grid.is_free(pose.x, pose.y));
    }
    assert!(blocked, "the wall or furniture stopped the base");
    assert!(
        pose.x > 0.3 - 0.05,
        "stopped {} m from the west wall",
        pose.x
    );
}

#[test]
fn regions_in_front_of_the_fridge_and_a_drawer_are_boxes_in_their_frames() {
    let apartment = Apartment::new(3, 5).unwrap();
    for (name, frame, min, max) in [
        ("fridge_door", apartment.articulation("fridge_door").unwrap().furniture_frame, [1.0, -0.5], [1.8, 0.5]),
        ("drawer_middle", apartment.articulation("drawer_middle").unwrap().handle_frame, [0.30, -0.35], [0.45, 0.35]),
    ] {
        let cells = apartment.grid.cells_in_box(&frame, min, max);
        assert!(!cells.is_empty(), "{name}: the region has navigable cells");
        for cell in cells {
            let [x, y] = apartment.grid.center(cell);
            let local = frame.inverse_transform_point(&nalgebra::Point3::new(x, y, frame.translation.z));
            assert!(local.x >= min[0] && local.x <= max[0] && local.y >= min[1] && local.y <= max[1], "{name}: {local:?}");
            assert!(apartment.grid.is_navigable(cell));
        }
        // The region lies in front of the furniture: +x of the frame points into the room.
        let ahead = frame * nalgebra::Point3::new(max[0], 0.0, 0.0);
        assert!(apartment.grid.cell_at(ahead.x, ahead.y).is_some_and(|c| apartment.grid.is_navigable(c)), "{name}");
    }
}

#[test]
fn clearance_counts_the_room_to_the_nearest_blocked_cell_and_the_kept_clear_field_charges_for_edges() {
    // 11 × 7 cells, column 0 blocked: a cell's clearance is its distance from column 0.
    let (cols, rows) = (11, 7);
    let clear: Vec<bool> = (0..rows * cols).map(|i| i % cols != 0).collect();
    let grid = NavGrid::from_clear_cells([0.0, 0.0], cols, rows, clear);
    let cell = 0.05;
    let clearance = grid.clearance();
    assert_eq!(clearance.at((0, 3)), 0.0);
    for c in 1..cols {
        assert!((clearance.at((c, 3)) - c as f64 * cell).abs() < 1e-9, "column {c}: {}", clearance.at((c, 3)));
    }
    // Toward a source at the far end, a margin of 0.1 m: only column 1 (0.05 m of room) costs
    // more, 1 + 3 × (0.1 − 0.05) / 0.1 = 2.5 times its length.
    let margin = 0.1;
    let kept = grid.distances_keeping_clear(&[(10, 3)], margin);
    let geodesic = grid.distances_from(&[(10, 3)]);
    assert!((kept.at((5, 3)) - geodesic.at((5, 3))).abs() < 1e-9, "roomy cells cost their length");
    assert!((kept.at((1, 3)) - (8.0 * cell + 2.5 * cell)).abs() < 1e-9, "{}", kept.at((1, 3)));
    for r in 0..rows {
        for c in 1..cols {
            assert!(kept.at((c, r)) >= geodesic.at((c, r)) - 1e-12, "never below the geodesic");
        }
    }
}

#[test]
fn a_target_out_of_the_region_radius_reach_gets_the_cells_nearest_to_it() {
    use m3::task::navigate::{REGION_SLACK, region_cells};
    let apartment = Apartment::new(0, 0).unwrap();
    let grid = &apartment.grid;
    let table = apartment.receptacle("table1").unwrap().surface_center();
    let target = [table.x, table.y];
    let distance = |c: &m3::scene::Cell| {
        let [x, y] = grid.center(*c);
        (x - target[0]).hypot(y - target[1])
    };
    // The table's middle is farther than 0.3 m from every cell: the radius alone finds none.
    assert!(grid.cells_within(target[0], target[1], 0.3).is_empty());
    let region = region_cells(&apartment, "table1", target, 0.3);
    let nearest = grid.navigable_cells().map(|c| distance(&c)).fold(f64::INFINITY, f64::min);
    assert!(!region.is_empty());
    assert!(region.iter().all(|c| distance(c) <= nearest + REGION_SLACK + 1e-9));
    assert!(region.iter().any(|c| (distance(c) - nearest).abs() < 1e-9), "the nearest cell is in it");
    // Within reach, the radius decides as before.
    assert_eq!(region_cells(&apartment, "table1", target, 0.8), grid.cells_within(target[0], target[1], 0.8));
}

#[test]
fn inverse_kinematics_holds_a_joint_at_its_limit_and_moves_the_others() {
    let robot = fetch();
    let model = Arc::new(Model::from_xml_string(&robot.standalone_mjcf().unwrap()).unwrap());
    let arm = Robot::bind(&model, &robot).unwrap();
    let mut data = Data::new(&model).unwrap();
    arm.reset_to_rest(&mut data).unwrap();
    // The shoulder lift (joint 1) at its lower limit, −1.221 rad: raising the hand would push
    // it further.
    let mut q = arm.rest_pose().to_vec();
    let to_limit = -1.221 - q[1];
    q[1] = -1.221;
    arm.set_arm(&mut data, &q);
    let mut deltas = [0.0; 7];
    deltas[1] = to_limit - 0.1;
    arm.add_to_arm_targets(&mut data, &deltas);
    assert!((arm.arm_targets(&data)[1] + 1.221).abs() < 1e-9, "the target is clamped at the limit");
    data.forward().unwrap();
    let up = nalgebra::Vector3::new(0.0, 0.0, 0.02);
    let dq = arm.inverse_kinematics_step(&data, up, 0.05).unwrap();
    assert_eq!(dq[1], 0.0, "the joint at its limit is held: {dq:?}");
    let moved = arm.arm_jacobian(&data).unwrap() * nalgebra::SVector::<f64, 7>::from_column_slice(&dq);
    assert!(moved.z > 0.5 * up.z, "the other joints still raise the hand: {moved:?}");
    // Away from the limit the same step uses the shoulder too.
    arm.set_arm(&mut data, arm.rest_pose());
    arm.add_to_arm_targets(&mut data, &{
        let mut back = [0.0; 7];
        back[1] = -to_limit + 0.1;
        back
    });
    data.forward().unwrap();
    assert_ne!(arm.inverse_kinematics_step(&data, up, 0.05).unwrap()[1], 0.0);
}

/// A one-object world: an object of `kind` named `name` at `position`, over a floor (a plane,
/// which MuJoCo makes infinite).
fn lone_object(kind: &m3::scene::objects::ObjectKind, name: &str, position: [f64; 3]) -> (Arc<Model>, Data, m3::task::grasp::Graspable) {
    use m3::mujoco::mjcf::Element;
    let mjcf = Element::new("mujoco")
        .child(Element::new("option").attr("timestep", m3::PHYSICS_TIMESTEP).attr("cone", "elliptic"))
        .child(
            Element::new("worldbody")
                .child(Element::new("geom").attr("type", "plane").attr("size", "20 20 0.1"))
                .child(kind.body(name, position, [1.0, 0.0, 0.0, 0.0])),
        );
    let model = Arc::new(Model::from_xml_string(&mjcf.to_xml()).unwrap());
    let object = m3::task::grasp::Graspable::bind(&model, name).unwrap();
    let data = Data::new(&model).unwrap();
    (model, data, object)
}

#[test]
fn an_object_thrown_at_21_m_per_s_flies_no_faster_than_the_speed_limit() {
    use m3::task::grasp::MAX_OBJECT_SPEED;
    // As fast as the object traced flying off in a Pick episode (0.7 m a control step).
    let (_model, mut data, thrown) = lone_object(&m3::scene::objects::CATALOG[0], "thrown", [0.0, 0.0, 1.0]);
    data.qvel_mut()[0..3].copy_from_slice(&[20.0, 6.0, 2.0]);
    let mut fastest = 0.0f64;
    for _ in 0..120 {
        data.step().unwrap();
        thrown.limit_motion(&mut data);
        fastest = fastest.max(data.qvel()[0..3].iter().map(|v| v * v).sum::<f64>().sqrt());
    }
    assert!(fastest <= MAX_OBJECT_SPEED * 1.0001, "flew at {fastest:.1} m/s");
    assert!(fastest > MAX_OBJECT_SPEED * 0.9, "slowed to {fastest:.1} m/s, below the limit");
}

#[test]
fn the_speed_limit_leaves_an_object_dropped_from_two_metres_alone() {
    // A fall from 2 m lands at 6.3 m/s: the limit must not touch it, so the limited fall is
    // the free fall, step for step.
    let fall = |limited: bool| {
        let (_model, mut data, dropped) = lone_object(&m3::scene::objects::CATALOG[0], "dropped", [0.0, 0.0, 2.0]);
        let mut heights = Vec::new();
        for _ in 0..(0.8 / m3::PHYSICS_TIMESTEP) as usize {
            data.step().unwrap();
            if limited {
                dropped.limit_motion(&mut data);
            }
            heights.push(data.qpos()[2]);
        }
        heights
    };
    let free = fall(false);
    assert!(free.last().unwrap() < &0.2, "the object did not land: {:.2} m", free.last().unwrap());
    assert_eq!(fall(true), free);
}

#[test]
fn objects_squeezed_out_spinning_land_without_the_physics_diverging() {
    use m3::scene::objects::CATALOG;
    use m3::task::grasp::MAX_OBJECT_SPIN;
    // Each object let fall 2 cm onto the floor spinning as one squeezed out of the gripper did in
    // a traced episode (about 240 rad/s), two seconds at 120 Hz.
    let lands = |kind: &m3::scene::objects::ObjectKind, limited: bool| -> Result<f64, String> {
        let (_model, mut data, spinner) = lone_object(kind, "spinner", [0.0, 0.0, 0.07]);
        data.qvel_mut()[3..6].copy_from_slice(&[120.0, 105.0, 178.0]);
        let mut fastest = 0.0f64;
        for step in 0..240 {
            let warnings = data.step().unwrap();
            if warnings.reset_the_state() {
                return Err(format!("{} diverged at step {step}: {warnings}", kind.id));
            }
            if limited {
                spinner.limit_motion(&mut data);
            }
            fastest = fastest.max(data.qvel()[3..6].iter().map(|w| w * w).sum::<f64>().sqrt());
        }
        Ok(fastest)
    };
    let diverged_unlimited = CATALOG.iter().filter(|kind| lands(kind, false).is_err()).count();
    assert!(diverged_unlimited >= 5, "without the limit most of them diverge: {diverged_unlimited} of 10");
    for kind in &CATALOG {
        let fastest = lands(kind, true).unwrap();
        assert!(fastest <= MAX_OBJECT_SPIN * 1.0001, "{} spun at {fastest:.0} rad/s", kind.id);
    }
}
