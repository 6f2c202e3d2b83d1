//! Draws one episode: a top-down map of its scene with the clutter (grey), the targets' starts
//! (red) and their goals (blue), and an overview render with the objects in place.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use m3::episode::read_episodes;
use m3::io::save_rgb_png;
use m3::mujoco::Renderer;
use m3::scene::{Apartment, OVERVIEW_CAMERA, top_down_map};

#[derive(Parser, Debug)]
#[command(about = "Draw an episode of an episode file: its map with targets and goals, and a render")]
struct Args {
    /// Episode file (.jsonl or .jsonl.gz).
    #[arg(default_value = "episodes/tidy_house/cross_configuration.jsonl.gz")]
    episodes: PathBuf,
    /// Which episode of the file (its line, from 0).
    #[arg(long, default_value_t = 0)]
    index: usize,
    /// Width of the render in pixels (height is 3/4 of it).
    #[arg(long, default_value_t = 800)]
    width: usize,
    /// Directory for the pictures.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

const CLUTTER: [u8; 3] = [120, 120, 120];
const START: [u8; 3] = [220, 40, 40];
const GOAL: [u8; 3] = [30, 110, 230];

fn run(args: &Args) -> m3::cli::Outcome {
    let episodes = read_episodes(&args.episodes)?;
    let count = episodes.len();
    let episode = episodes.into_iter().nth(args.index).ok_or_else(|| format!("{} holds {count} episodes, not {}", args.episodes.display(), args.index + 1))?;
    let apartment = Apartment::new(episode.scene.macro_id, episode.scene.micro_id)?;
    let target_names: Vec<&str> = episode.targets.iter().map(|t| t.object.as_str()).collect();
    let mut marks: Vec<([f64; 2], [u8; 3])> = episode
        .objects
        .iter()
        .filter(|o| !target_names.contains(&o.name.as_str()))
        .map(|o| ([o.position[0], o.position[1]], CLUTTER))
        .collect();
    for t in &episode.targets {
        marks.push(([t.start[0], t.start[1]], START));
        marks.push(([t.goal[0], t.goal[1]], GOAL));
    }
    let stem = format!("{}_{}_{}", episode.task.name(), episode.split.name(), episode.episode_id);
    save_rgb_png(&args.out.join(format!("{stem}_map.png")), &top_down_map(&apartment, &marks))?;
    let mut scene = episode.load_scene(Some(apartment.default_robot_start()))?;
    let mut renderer = Renderer::new(&scene.model)?;
    let camera = scene.model.camera_id(OVERVIEW_CAMERA)?;
    let image = renderer.rgb(&mut scene.data, camera, args.width, args.width * 3 / 4)?;
    save_rgb_png(&args.out.join(format!("{stem}_overview.png")), &image)?;
    let plan: Vec<String> = episode.targets.iter().map(|t| format!("{} {} → {}", episode.object(&t.object).map_or("?", |o| o.ycb_id.as_str()), t.start_receptacle, t.goal_receptacle)).collect();
    Ok(format!(
        "{} episode {} in scene ({}, {}): {} objects; targets: {}; wrote {}/{stem}_{{map,overview}}.png",
        episode.task.name(), episode.episode_id, episode.scene.macro_id, episode.scene.micro_id,
        episode.objects.len(), plan.join(", "), args.out.display()
    ))
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
