//! The paper's two depth cameras in the apartment (`cargo bench --bench render`): one frame of
//! the head and arm cameras at 128², rendered as before `Renderer::for_depth` and `depth_views`
//! (two single renders by a full renderer, every geom drawn, the floor's 0.1 m grid) and as an
//! environment renders them now (one `depth_views` of a depth renderer: one scene update, each
//! view drawing only the geoms in its frustum, the floor as one cell), alternating frame by
//! frame on the starts of four Pick episodes; the new frame's parts from
//! `Renderer::last_depth_times`.
//! Prints medians in ms as a Markdown table. `M3_BENCH_ROUNDS` sets the rounds (default 5).

use std::path::Path;
use std::time::Instant;

use m3::mujoco::{DepthTimes, Renderer};
use m3::task::{EnvConfig, RearrangeEnv};

const SIDE: usize = 128;
const FRAMES: usize = 100;

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values[values.len() / 2]
}

fn main() {
    let rounds: usize = std::env::var("M3_BENCH_ROUNDS").ok().and_then(|r| r.parse().ok()).unwrap_or(5);
    let config = EnvConfig::from_file(Path::new("configs/skills/pick_mobile.toml")).unwrap();
    let mut env = RearrangeEnv::new(config).unwrap();
    let (mut before, mut after) = (Vec::new(), Vec::new());
    let mut parts: Vec<DepthTimes> = Vec::new();
    let mut drawn = Vec::new();
    for round in 0..rounds {
        env.reset(Some(round as u64 % 4)).unwrap();
        let state = env.state_mut().unwrap();
        let model = state.scene.model.clone();
        let cameras = [model.camera_id("head_depth").unwrap(), model.camera_id("arm_depth").unwrap()];
        let data = &mut state.scene.data;
        let mut whole = Renderer::new(&model).unwrap();
        whole.set_frustum_culling(false);
        let mut culled = Renderer::for_depth(&model).unwrap();
        let (mut one, mut both) = (vec![0.0; SIDE * SIDE], vec![0.0; 2 * SIDE * SIDE]);
        for frame in 0..FRAMES + 10 {
            let clock = Instant::now();
            for &camera in &cameras {
                whole.depth_into(data, camera, SIDE, SIDE, &mut one).unwrap();
            }
            let old = clock.elapsed().as_secs_f64();
            let clock = Instant::now();
            culled.depth_views(data, &cameras, SIDE, SIDE, &mut both).unwrap();
            let new = clock.elapsed().as_secs_f64();
            // The first frames compile llvmpipe's shaders.
            if frame >= 10 {
                before.push(old * 1e3);
                after.push(new * 1e3);
                parts.push(culled.last_depth_times());
            }
        }
        drawn.push(culled.last_geoms_drawn());
    }
    let part = |f: fn(&DepthTimes) -> f64| median(parts.iter().map(|p| f(p) * 1e3).collect());
    println!("| two 128² depth views, the apartment | ms per frame (median) |");
    println!("|---|---|");
    println!("| before: two renders, every geom drawn, the floor's grid | {:.3} |", median(before.clone()));
    println!("| after: `depth_views` of `Renderer::for_depth`, frustum culled | {:.3} |", median(after.clone()));
    println!("| after / before | {:.2} |", median(after) / median(before));
    println!("| after's parts: scene update (once, and the second camera) | {:.3} |", part(|p| p.scene_update));
    println!("| choosing each view's geoms | {:.3} |", part(|p| p.culling));
    println!("| drawing | {:.3} |", part(|p| p.draw));
    println!("| reading back | {:.3} |", part(|p| p.read_back));
    println!("| converting to metres | {:.3} |", part(|p| p.conversion));
    println!("\nGeoms drawn per view (head, arm) of the scene's, at each round's last frame: {drawn:?}");
}
