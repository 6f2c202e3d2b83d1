//! Physics step rate and render cost, measured side by side in one run (`cargo bench`).
//!
//! - mj_step through the wrapper (`Data::step`) against a minimal loop over the raw FFI, on the
//!   same model, alternating in rounds so that machine noise hits both alike;
//! - one thread against two threads (one `Data` each, one shared `Model`);
//! - tuned depth renders at 128×128 (one and two cameras) and a 256×256 RGB render.
//!
//! Prints medians as a Markdown table (copy it into BENCHMARKS.md). `M3_BENCH_ROUNDS` sets the
//! number of rounds (default 15).

mod common;

use std::sync::{Arc, mpsc};
use std::time::Instant;

use m3::mujoco::{Data, Model, Renderer, ffi};
use m3::robot::{Robot, RobotModel};
use m3::scene::Apartment;

use common::median;

/// CPU time of the calling thread. This machine is a VM whose host takes its cores away for a
/// fifth of the time or more (steal time); wall-clock rates swing 3× from one second to the next,
/// while thread CPU time leaves the stolen time out.
fn thread_cpu_seconds() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid clock id and a valid out-pointer.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

/// Wall-clock and CPU seconds spent in one contender's turn.
#[derive(Default, Clone, Copy)]
struct Spent {
    wall: f64,
    /// Summed over the contender's threads.
    cpu: f64,
}

fn timed(f: impl FnOnce()) -> Spent {
    let (wall, cpu) = (Instant::now(), thread_cpu_seconds());
    f();
    Spent {
        wall: wall.elapsed().as_secs_f64(),
        cpu: thread_cpu_seconds() - cpu,
    }
}

/// `steps` raw mj_step calls: the minimal loop the wrapper is measured against.
fn direct(model: &Model, raw: *mut ffi::mjData, steps: usize) -> Spent {
    timed(|| {
        for _ in 0..steps {
            // SAFETY: raw was made by mj_makeData for this model and is used by this thread only.
            unsafe { ffi::mj_step(model.as_ptr(), raw) };
        }
    })
}

fn wrapper_steps(data: &mut Data, steps: usize) {
    for _ in 0..steps {
        data.step().expect("benchmark scenes step cleanly");
    }
}

/// Puts a freshly reset Data in the benchmark's starting state (the same for every contender).
type Prepare = &'static (dyn Fn(&mut Data) + Sync);

/// What the main thread asks of a worker thread.
enum Command {
    Reset,
    Step(usize),
}

/// Worker threads that each own one Data for the whole run, as a vector environment's threads
/// do (spawning threads per turn would move each Data to another core's cache every time).
struct Workers {
    commands: Vec<mpsc::Sender<Command>>,
    results: mpsc::Receiver<f64>,
}

impl Workers {
    fn spawn<'scope>(
        scope: &'scope std::thread::Scope<'scope, '_>,
        model: &Arc<Model>,
        threads: usize,
        prepare: Prepare,
    ) -> Workers {
        let (report, results) = mpsc::channel();
        let commands = (0..threads)
            .map(|_| {
                let (command, inbox) = mpsc::channel();
                let report = report.clone();
                let mut data = Data::new(model).unwrap();
                scope.spawn(move || {
                    for command in inbox {
                        match command {
                            Command::Reset => {
                                data.reset();
                                prepare(&mut data);
                            }
                            Command::Step(steps) => report
                                .send(timed(|| wrapper_steps(&mut data, steps)).cpu)
                                .unwrap(),
                        }
                    }
                });
                command
            })
            .collect();
        Workers { commands, results }
    }

    fn reset(&self) {
        self.commands
            .iter()
            .for_each(|c| c.send(Command::Reset).unwrap());
    }

    fn step(&self, steps: usize) -> Spent {
        let start = Instant::now();
        self.commands
            .iter()
            .for_each(|c| c.send(Command::Step(steps)).unwrap());
        let cpu = (0..self.commands.len())
            .map(|_| self.results.recv().unwrap())
            .sum();
        Spent {
            wall: start.elapsed().as_secs_f64(),
            cpu,
        }
    }
}

/// Steps per second, medians over rounds, by wall clock and by CPU time.
struct Rates {
    wall: f64,
    cpu: f64,
}

struct PhysicsResult {
    direct: Rates,
    wrapper: Rates,
    /// Aggregate of both threads: by wall clock, total steps over elapsed time; by CPU time, the
    /// sum of each thread's own rate.
    two_threads: Rates,
}

/// Each round steps every contender `chunks × chunk` steps from the reset state, taking turns
/// chunk by chunk (in alternating order), so that the machine's slow moments hit all alike.
fn bench_physics(
    model: &Arc<Model>,
    prepare: Prepare,
    chunk: usize,
    chunks: usize,
    rounds: usize,
) -> PhysicsResult {
    let model = Arc::clone(model);
    let mut single = Data::new(&model).unwrap();
    // SAFETY: freed below; used by this thread only.
    let raw = unsafe { ffi::mj_makeData(model.as_ptr()) };
    let mut rates: [(Vec<f64>, Vec<f64>); 3] = Default::default();
    std::thread::scope(|scope| {
        let pair = Workers::spawn(scope, &model, 2, prepare);
        for _ in 0..rounds {
            // SAFETY: raw belongs to model.
            unsafe { ffi::mj_resetData(model.as_ptr(), raw) };
            single.reset();
            pair.reset();
            let mut spent = [Spent::default(); 3];
            for c in 0..chunks {
                for k in 0..3 {
                    let k = if c % 2 == 0 { k } else { 2 - k };
                    let s = match k {
                        0 => direct(&model, raw, chunk),
                        1 => timed(|| wrapper_steps(&mut single, chunk)),
                        _ => pair.step(chunk),
                    };
                    spent[k].wall += s.wall;
                    spent[k].cpu += s.cpu;
                }
            }
            let steps = (chunk * chunks) as f64;
            for (k, threads) in [1.0, 1.0, 2.0].into_iter().enumerate() {
                rates[k].0.push(threads * steps / spent[k].wall);
                // Each thread ran `steps` in its share of the CPU time: threads² · steps / total.
                rates[k].1.push(threads * threads * steps / spent[k].cpu);
            }
        }
    });
    // SAFETY: made by mj_makeData above.
    unsafe { ffi::mj_deleteData(raw) };
    let [d, w, t] = rates.map(|(wall, cpu)| Rates {
        wall: median(wall),
        cpu: median(cpu),
    });
    PhysicsResult {
        direct: d,
        wrapper: w,
        two_threads: t,
    }
}

/// YCB boxes lying flat, all low enough for the drawers (half extents, m; mass, kg). Cans are
/// left out: MuJoCo 2.2 finds one contact point between a cylinder and a box (general convex
/// collision), so a can on a shelf rocks; the object catalog will need a steadier collision shape.
const OBJECTS: [([f64; 3], f64); 5] = [
    ([0.0564, 0.0449, 0.0194], 0.187), // 008 pudding box
    ([0.0446, 0.0365, 0.0151], 0.097), // 009 gelatin box
    ([0.0508, 0.0286, 0.0418], 0.37),  // 010 potted meat can
    ([0.0466, 0.088, 0.0239], 0.514),  // 004 sugar box, on its side
    ([0.082, 0.1067, 0.0359], 0.411),  // 003 cracker box, on its side
];

/// Apartment (0, 0) with the Fetch at its default start and `count` free objects laid out
/// round-robin on the twelve receptacles.
fn apartment_with_objects(count: usize) -> (Arc<Model>, Robot) {
    use m3::mujoco::mjcf::{Element, numbers};
    let apartment = Apartment::new(0, 0).unwrap();
    let robot_model = RobotModel::fetch().unwrap();
    let mut bodies = Vec::new();
    let receptacles = &apartment.receptacles;
    for i in 0..count {
        let receptacle = &receptacles[i % receptacles.len()];
        let slot = i / receptacles.len();
        let (size, mass) = OBJECTS[i % OBJECTS.len()];
        let half_height = size[2];
        let shape = &receptacle.shape;
        // The objects on one receptacle stand in a row along its longer side, 0.22 m apart.
        let here = (count - i % receptacles.len()).div_ceil(receptacles.len());
        let along = 0.22 * (slot as f64 - (here as f64 - 1.0) / 2.0);
        let (dx, dy) = if shape.half_extents.x > shape.half_extents.y { (along, 0.0) } else { (0.0, along) };
        let local = nalgebra::Point3::new(
            shape.center.x + dx,
            shape.center.y + dy,
            shape.center.z - shape.half_extents.z + half_height + 0.002,
        );
        let p = receptacle.body_frame * local;
        bodies.push(
            Element::new("body")
                .attr("name", format!("object{i}"))
                .vector("pos", &[p.x, p.y, p.z])
                .child(Element::new("freejoint"))
                .child(
                    Element::new("geom")
                        .attr("type", "box")
                        .vector("size", &size)
                        .attr("mass", numbers(&[mass]))
                        .attr("rgba", "0.8 0.3 0.2 1"),
                ),
        );
    }
    let xml = apartment.mjcf(Some((&robot_model, apartment.default_robot_start())), bodies)
        .unwrap();
    let model = Arc::new(Model::from_xml_string(&xml).unwrap());
    let robot = Robot::bind(&model, &robot_model).unwrap();
    (model, robot)
}

/// How far (m) the furthest-moving body travels in `steps` steps from the rest state: a check
/// that the benchmark's objects rest stably rather than fall or explode.
fn largest_drift(model: &Arc<Model>, robot: &Robot, steps: usize) -> f64 {
    let mut data = Data::new(model).unwrap();
    robot.reset_to_rest(&mut data).unwrap();
    let start: Vec<_> = (0..model.nbody())
        .map(|b| data.body_pose(b).unwrap().translation.vector)
        .collect();
    for _ in 0..steps {
        data.step().unwrap();
    }
    (0..model.nbody())
        .map(|b| (data.body_pose(b).unwrap().translation.vector - start[b]).norm())
        .fold(0.0, f64::max)
}

/// Seconds the host took from this VM (the `steal` column of /proc/stat), summed over cores.
fn stolen_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    let ticks = stat
        .lines()
        .next()
        .and_then(|cpu| cpu.split_whitespace().nth(8))
        .and_then(|s| s.parse::<f64>().ok());
    ticks.unwrap_or(0.0) / 100.0
}

/// Median milliseconds per frame of `render`, over `frames` frames after a warm-up.
fn per_frame_ms(frames: usize, mut render: impl FnMut()) -> f64 {
    for _ in 0..10 {
        render();
    }
    let times = (0..frames)
        .map(|_| {
            let start = Instant::now();
            render();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    median(times)
}

/// `physics loop direct|wrapper|forward|kinematics SCENE CALLS`: only that loop (mj_step raw or
/// through the wrapper; mj_forward; the kinematics alone: mj_kinematics, mj_comPos,
/// mj_camlight), for counting instructions under valgrind (scripts/bench-overhead.sh,
/// scripts/bench-forward.sh), which the machine's noise cannot touch. SCENE is an MJCF file
/// (from its reset state) or `apartment` (the apartment with the Fetch at rest and 25 objects,
/// after 120 steps of settling).
fn run_one_loop(args: &[String]) {
    let [kind, path, calls] = args else {
        eprintln!("usage: physics loop direct|wrapper|forward|kinematics SCENE CALLS");
        std::process::exit(2);
    };
    let calls: usize = calls.parse().expect("CALLS is a number");
    let (model, mut data) = if path == "apartment" {
        let (model, robot) = apartment_with_objects(25);
        let mut data = Data::new(&model).unwrap();
        robot.reset_to_rest(&mut data).unwrap();
        wrapper_steps(&mut data, 120);
        (model, data)
    } else {
        let model = Arc::new(Model::from_xml_file(path).unwrap());
        let mut data = Data::new(&model).unwrap();
        data.reset();
        (model, data)
    };
    match kind.as_str() {
        "direct" => {
            // SAFETY: made, stepped and freed here, on this thread.
            let raw = unsafe { ffi::mj_makeData(model.as_ptr()) };
            direct(&model, raw, calls);
            unsafe { ffi::mj_deleteData(raw) };
        }
        "wrapper" => wrapper_steps(&mut data, calls),
        "forward" => {
            for _ in 0..calls {
                data.forward().expect("benchmark scenes compute cleanly");
            }
        }
        "kinematics" => {
            for _ in 0..calls {
                // SAFETY: the model's own data, on this thread; these only compute positions.
                unsafe {
                    ffi::mj_kinematics(model.as_ptr(), data.as_mut_ptr());
                    ffi::mj_comPos(model.as_ptr(), data.as_mut_ptr());
                    ffi::mj_camlight(model.as_ptr(), data.as_mut_ptr());
                }
            }
        }
        other => panic!("unknown loop {other}"),
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("loop") {
        return run_one_loop(&args[1..]);
    }
    // `cargo bench` passes --bench; a filter argument is not supported and ignored.
    let rounds = std::env::var("M3_BENCH_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(15);
    println!(
        "MuJoCo {} , {rounds} rounds, medians\n",
        m3::mujoco::version()
    );
    println!(
        "| scene | nv | clock | direct mj_step, 1 thread (steps/s) | wrapper, 1 thread | wrapper / direct | wrapper, 2 threads | 2 threads / 1 |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (wall, stolen) = (Instant::now(), stolen_seconds());
    for (path, chunk) in [("mjcf/arm.xml", 1_000), ("mjcf/clutter.xml", 100)] {
        let model = Arc::new(Model::from_xml_file(path).unwrap());
        let nv = model.nv();
        let r = bench_physics(&model, &|_| {}, chunk, 10, rounds);
        for (clock, pick) in [
            ("wall", (|r: &Rates| r.wall) as fn(&Rates) -> f64),
            ("cpu", |r: &Rates| r.cpu),
        ] {
            let (d, w, t) = (pick(&r.direct), pick(&r.wrapper), pick(&r.two_threads));
            println!(
                "| {path} | {nv} | {clock} | {d:.0} | {w:.0} | {:.3} | {t:.0} | {:.2} |",
                w / d,
                t / w
            );
        }
    }
    let (model, robot) = apartment_with_objects(25);
    let robot: &'static Robot = Box::leak(Box::new(robot));
    let prepare: Prepare = Box::leak(Box::new(|data: &mut Data| {
        robot.reset_to_rest(data).unwrap()
    }));
    let r = bench_physics(&model, prepare, 100, 10, rounds);
    let settled = largest_drift(&model, robot, 240);
    for (clock, pick) in [
        ("wall", (|r: &Rates| r.wall) as fn(&Rates) -> f64),
        ("cpu", |r: &Rates| r.cpu),
    ] {
        let (w, t) = (pick(&r.wrapper), pick(&r.two_threads));
        println!(
            "| apartment (0, 0) + Fetch + 25 objects | {} | {clock} | — | {w:.0} | — | {t:.0} | {:.2} |",
            model.nv(),
            t / w
        );
    }
    let stolen = (stolen_seconds() - stolen) / (2.0 * wall.elapsed().as_secs_f64());
    println!(
        "\nIn the apartment, after 2 s at rest the furthest-moving body had moved {:.2} mm.",
        settled * 1e3
    );
    println!(
        "\nThe host took {:.0}% of this VM's core time during the physics runs (steal).",
        stolen * 100.0
    );

    let model = Arc::new(Model::from_xml_file("mjcf/clutter.xml").unwrap());
    let mut data = Data::new(&model).unwrap();
    let mut renderer = Renderer::new(&model).unwrap();
    let head = model.camera_id("head_depth").unwrap();
    let arm = model.camera_id("arm_camera").unwrap();
    let overview = model.camera_id("overview").unwrap();
    let mut depth = vec![0.0f32; 128 * 128];
    let frames = 20 * rounds;
    let one = per_frame_ms(frames, || {
        renderer
            .depth_into(&mut data, head, 128, 128, &mut depth)
            .unwrap()
    });
    let two = per_frame_ms(frames, || {
        renderer
            .depth_into(&mut data, head, 128, 128, &mut depth)
            .unwrap();
        renderer
            .depth_into(&mut data, arm, 128, 128, &mut depth)
            .unwrap();
    });
    let rgb = per_frame_ms(frames, || {
        renderer.rgb(&mut data, overview, 256, 256).unwrap();
    });
    println!(
        "\n| render ({}, mjcf/clutter.xml) | ms per frame |",
        renderer.backend().name()
    );
    println!("|---|---|");
    println!("| depth 128×128, 1 camera | {one:.2} |");
    println!("| depth 128×128, 2 cameras | {two:.2} |");
    println!("| RGB 256×256 | {rgb:.2} |");
}
