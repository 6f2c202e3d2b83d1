//! What one environment reset costs (`cargo bench --bench reset`), and where it goes: the
//! apartment (built the first time in a process, copied after), the grid rebuilt with the doors
//! as they stand (or kept, when they stand as before), the episode's MJCF scene written and
//! compiled, and the whole `RearrangeEnv::reset` (which also samples a start, settles one
//! control step and observes; its apartments are already built by then). Place's early training
//! is reset-bound: an untrained policy releases within a step or two, and each release ends the
//! episode.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use m3::episode::read_episodes;
use m3::scene::Apartment;
use m3::task::{EnvConfig, RearrangeEnv};

use common::median;

const RESETS: usize = 40;

fn main() {
    let (mut build_times, mut copy_times, mut door_times, mut same_door_times) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (macro_id, micro_id) in (0..5).flat_map(|m| (0..8).map(move |v| (m, v))) {
        let start = Instant::now();
        Apartment::new(macro_id, micro_id).unwrap();
        build_times.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        let mut apartment = Apartment::new(macro_id, micro_id).unwrap();
        copy_times.push(start.elapsed().as_secs_f64());
        let fridge = BTreeMap::from([("fridge_door".to_string(), 1.5)]);
        let start = Instant::now();
        apartment.open_doors(&fridge);
        door_times.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        apartment.open_doors(&fridge);
        same_door_times.push(start.elapsed().as_secs_f64());
    }
    let episodes = read_episodes(Path::new("episodes/tidy_house/cross_configuration.jsonl.gz")).unwrap();
    let mut scene_times = Vec::new();
    for episode in episodes.iter().take(RESETS) {
        let apartment = Apartment::new(episode.scene.macro_id, episode.scene.micro_id).unwrap();
        let start = Instant::now();
        episode.load_scene_in(&apartment, Some(apartment.default_robot_start())).unwrap();
        scene_times.push(start.elapsed().as_secs_f64());
    }
    let mut reset_times = Vec::new();
    for skill in ["place_mobile", "pick_mobile"] {
        let mut config = EnvConfig::from_file(Path::new(&format!("configs/skills/{skill}.toml"))).unwrap();
        config.observation.sensors.retain(|s| !matches!(s, m3::task::Sensor::HeadDepth | m3::task::Sensor::ArmDepth));
        let mut env = RearrangeEnv::new(config).unwrap();
        let mut times = Vec::new();
        for seed in 0..RESETS as u64 {
            let start = Instant::now();
            env.reset(Some(seed)).unwrap();
            times.push(start.elapsed().as_secs_f64());
        }
        reset_times.push((skill, median(times)));
    }
    let ms = |t: f64| t * 1e3;
    println!("medians over 40 scenes (5 macro layouts x 8 micro variations) and {RESETS} TidyHouse cross-configuration episodes, ms:");
    println!("  Apartment::new, first in the process (a build: furniture, grid) {:7.3}", ms(median(build_times)));
    println!("  Apartment::new again (a copy)                                   {:7.3}", ms(median(copy_times)));
    println!("  Apartment::open_doors, the fridge door opened (the grid again)  {:7.3}", ms(median(door_times)));
    println!("  Apartment::open_doors, the same doors again                     {:7.3}", ms(median(same_door_times)));
    println!("  the episode's MJCF scene, written and compiled                  {:7.3}", ms(median(scene_times)));
    for (skill, t) in reset_times {
        println!("  RearrangeEnv::reset, {skill:<43}{:7.3}", ms(t));
    }
}
