//! Writes what an apartment looks like: a top-down map (navigable cells, furniture, receptacle
//! surfaces, handles, the robot's start), third-person RGB renders of the scene with the robot, and
//! the robot's two depth images.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

use clap::Parser;
use m3::io::{save_gray_png, save_rgb_png};
use m3::mujoco::{Data, Model, Renderer};
use m3::robot::{Robot, RobotModel};
use m3::scene::{Apartment, OVERVIEW_CAMERA, top_down_map};

#[derive(Parser, Debug)]
#[command(
    about = "Draw an apartment (macro layout 0-4, micro variation 0-20) from above and render it"
)]
struct Args {
    /// Macro layout, 0–4 (4 is held out for cross-layout evaluation).
    #[arg(long = "macro", default_value_t = 0)]
    macro_id: usize,
    /// Micro variation, 0–20 (16–20 are held out for cross-configuration evaluation).
    #[arg(long = "micro", default_value_t = 0)]
    micro_id: usize,
    /// Width of the RGB renders in pixels (height is 3/4 of it).
    #[arg(long, default_value_t = 800)]
    width: usize,
    /// Directory for the pictures and the scene's MJCF.
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

fn run(args: &Args) -> m3::cli::Outcome {
    let apartment = Apartment::new(args.macro_id, args.micro_id)?;
    let robot_model = RobotModel::fetch()?;
    let start = apartment.default_robot_start();
    let xml = apartment.mjcf(Some((&robot_model, start)), Vec::new())?;
    let stem = format!("scene_{}_{}", args.macro_id, args.micro_id);
    m3::io::write_atomic(&args.out.join(format!("{stem}.xml")), xml.as_bytes())?;
    let map = top_down_map(&apartment, &[([start.x, start.y], [220, 40, 40])]);
    save_rgb_png(&args.out.join(format!("{stem}_map.png")), &map)?;

    let model = Arc::new(Model::from_xml_string(&xml)?);
    let robot = Robot::bind(&model, &robot_model)?;
    let mut data = Data::new(&model)?;
    robot.reset_to_rest(&mut data)?;
    let mut renderer = Renderer::new(&model)?;
    let (w, h) = (args.width, args.width * 3 / 4);
    for camera in [OVERVIEW_CAMERA, "third_person"] {
        let image = renderer.rgb(&mut data, model.camera_id(camera)?, w, h)?;
        save_rgb_png(&args.out.join(format!("{stem}_{camera}.png")), &image)?;
    }
    // What the robot's depth cameras see, as the policy will: 128×128, shown over 0–5 m.
    for camera in ["head_depth", "arm_depth"] {
        let depth = renderer.depth(&mut data, model.camera_id(camera)?, 128, 128)?;
        let preview = image::GrayImage::from_fn(128, 128, |x, y| {
            image::Luma([(depth.at(x as usize, y as usize) / 5.0 * 255.0).clamp(0.0, 255.0) as u8])
        });
        save_gray_png(&args.out.join(format!("{stem}_{camera}.png")), &preview)?;
    }
    Ok(format!(
        "scene ({}, {}): {} pieces of furniture, {} receptacles, {} navigable cells of 5 cm; robot at ({:.2}, {:.2}); wrote {}/{stem}{{.xml,_map.png,_{OVERVIEW_CAMERA}.png,_third_person.png,_head_depth.png,_arm_depth.png}}",
        args.macro_id,
        args.micro_id,
        apartment.furniture.len(),
        apartment.receptacles.len(),
        apartment.grid.navigable_count(),
        start.x,
        start.y,
        args.out.display()
    ))
}

fn main() -> ExitCode {
    m3::cli::finish(run(&Args::parse()))
}
