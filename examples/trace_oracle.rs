use std::path::Path;
use m3::task::oracle::Oracle;
use m3::task::{EnvConfig, RearrangeEnv};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let config = EnvConfig::from_file(Path::new(&args[1])).unwrap();
    let seed: u64 = args[2].parse().unwrap();
    let mut env = RearrangeEnv::new(config.clone()).unwrap();
    env.reset(Some(seed)).unwrap();
    let mut oracle = Oracle::for_config(&config);
    {
        let s = env.state().unwrap();
        println!("receptacle {} goal {:.3?} target {:.3?}", s.work_receptacle, s.goal.as_slice(), s.target_position().as_slice());
    }
    loop {
        let a = oracle.act(env.state().unwrap());
        let r = env.step(&a).unwrap();
        let s = env.state().unwrap();
        let b = s.robot.base_pose(s.data()).unwrap();
        println!("{:3} a=[{:+.2} {:+.2} g{:+.0}] q={:.3} eeh={:.3} eer={:.3} held={:?} base=({:.2},{:.2},{:.2}) f={:.0} r={:+.3} {:?}", s.steps, a[0], a.get(1).copied().unwrap_or(0.0), a.get(9).copied().unwrap_or(0.0), s.work_joint().unwrap_or(-1.0), s.ee_to_handle().min(s.target_to_goal()), s.ee_to_rest(), s.grasp.held(), b.x, b.y, b.yaw, s.force, r.reward, r.info.failure);
        if let Some(h) = s.handle() {
            if s.steps % 10 == 1 {
                let door = s.data().body_pose(h.body).unwrap();
                let bl = door.inverse_transform_point(&nalgebra::Point3::new(b.x, b.y, door.translation.z));
                let el = door.inverse_transform_point(&nalgebra::Point3::from(s.ee_position()));
                println!("      door frame: base ({:.2},{:.2}) ee ({:.2},{:.2},{:.2})", bl.x, bl.y, el.x, el.y, el.z);
            }
        }
        for c in s.data().contacts() {
            if c.force.norm() > 50.0 {
                let m = &s.scene.model;
                let n = |b| m.name(m3::mujoco::ObjKind::Body, b).unwrap_or("?").to_string();
                println!("      contact {} - {} f={:.0} d={:.3} at {:.2?}", n(c.body1), n(c.body2), c.force.norm(), c.distance, c.position.as_slice());
            }
        }
        if s.steps % 10 == 0 { println!("      target {:.3?}", s.target_position().as_slice()); }
        if r.terminated || r.truncated { println!("success {}", r.info.success); break; }
    }
}
