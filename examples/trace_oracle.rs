//! Traces one oracle episode step by step, for working on a skill's oracle:
//!
//! ```sh
//! cargo run --release --example trace_oracle -- configs/skills/close_fridge_mobile.toml 16
//! ```
//!
//! Each line: the step, the action (base linear and angular, gripper), the work articulation's
//! joint, the end-effector's distance to its handle, the target's to its goal, the hand's to rest, what
//! is held, the base pose, the collision force, the reward and any failure; every tenth step the
//! base and hand in the door's frame and the target's position; contacts over 50 N by body, with
//! where they are in the world and in the work receptacle's furniture's frame.

use std::path::Path;
use std::process::ExitCode;

use m3::mujoco::ObjKind;
use m3::oracle::Oracle;
use m3::task::{EnvConfig, RearrangeEnv};
use nalgebra::Point3;

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(config), Some(seed)) = (args.get(1), args.get(2)) else {
        return Err("usage: trace_oracle CONFIG SEED".into());
    };
    let config = EnvConfig::from_file(Path::new(config))?;
    let mut env = RearrangeEnv::new(config.clone())?;
    env.reset(Some(seed.parse()?))?;
    let mut oracle = Oracle::for_config(&config);
    let s = env.state().expect("reset made a state");
    println!("receptacle {} goal {:.3?} target {:.3?}", s.work_receptacle, s.goal.as_slice(), s.target_position().as_slice());
    if let Some(container) = s.apartment.container_of(&s.work_receptacle) {
        let t = container.furniture_frame.inverse_transform_point(&Point3::from(s.target_position()));
        println!("target in its furniture's frame ({:.3},{:.3},{:.3})", t.x, t.y, t.z);
    }
    loop {
        let action = oracle.act(env.state().expect("a state"));
        let result = env.step(&action)?;
        let s = env.state().expect("a state");
        let base = s.robot.base_pose(s.data())?;
        let gripper = action.get(9).copied().unwrap_or(0.0);
        println!(
            "{:3} a=[{:+.2} {:+.2} g{gripper:+.0}] q={:.3} ee-handle={:.3} target-goal={:.3} ee-rest={:.3} held={:?} base=({:.2},{:.2},{:.2}) f={:.0} r={:+.3} {:?}",
            s.steps,
            action[0],
            action.get(1).copied().unwrap_or(0.0),
            s.work_joint().unwrap_or(-1.0),
            s.ee_to_handle(),
            s.target_to_goal(),
            s.ee_to_rest(),
            s.grasp.held(),
            base.x,
            base.y,
            base.yaw,
            s.force.measured,
            result.reward,
            result.info.failure
        );
        if s.steps % 10 == 1 {
            if let Some(door) = s.handle().and_then(|h| s.data().body_pose(h.body).ok()) {
                let b = door.inverse_transform_point(&Point3::new(base.x, base.y, door.translation.z));
                let e = door.inverse_transform_point(&Point3::from(s.ee_position()));
                println!("      door frame: base ({:.2},{:.2}) hand ({:.2},{:.2},{:.2})", b.x, b.y, e.x, e.y, e.z);
            }
            println!("      target {:.3?}", s.target_position().as_slice());
            println!("      arm {:.2?} ee in base {:.2?}", s.robot.arm_positions(s.data()), s.robot.end_effector_in_base(s.data()).map(|e| [e.x, e.y, e.z]).unwrap_or_default());
        }
        for c in s.data().contacts().filter(|c| c.force.norm() > 50.0) {
            let name = |b| s.scene.model.name(ObjKind::Body, b).unwrap_or("?").to_string();
            let furniture = s.apartment.container_of(&s.work_receptacle).map(|f| f.furniture_frame.inverse_transform_point(&Point3::from(c.position)));
            println!("      contact {} - {} f={:.0} d={:.3} at {:.2?} (furniture frame {:.2?})", name(c.body1), name(c.body2), c.force.norm(), c.distance, c.position.as_slice(), furniture.map(|p| [p.x, p.y, p.z]));
        }
        if result.terminated || result.truncated {
            println!("success {}", result.info.success);
            return Ok(());
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
