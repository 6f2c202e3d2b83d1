//! A short video of an episode, as a GIF: the third-person camera's RGB beside the head
//! camera's depth, one frame every few control steps.

use std::path::Path;

use image::{Rgb, RgbImage};

use super::ChainError;
use crate::mujoco::Renderer;
use crate::task::observation::MAX_DEPTH;
use crate::task::state::EnvState;

const RGB_SIZE: (usize, usize) = (320, 240);
const DEPTH_SIDE: usize = 240;

/// Films an episode through `run_episode_watched`.
pub struct Recorder {
    /// Control steps between frames (at 30 Hz).
    every: usize,
    max_frames: usize,
    steps: usize,
    renderer: Option<Renderer>,
    frames: Vec<RgbImage>,
}

impl Recorder {
    pub fn new(every: usize, max_frames: usize) -> Recorder {
        Recorder { every: every.max(1), max_frames, steps: 0, renderer: None, frames: Vec::new() }
    }

    /// Called after every control step: renders a frame every `every` steps, up to the cap.
    pub fn watch(&mut self, state: &mut EnvState) -> Result<(), ChainError> {
        self.steps += 1;
        if !(self.steps - 1).is_multiple_of(self.every) || self.frames.len() >= self.max_frames {
            return Ok(());
        }
        let model = state.scene.model.clone();
        if self.renderer.is_none() {
            self.renderer = Some(Renderer::new(&model)?);
        }
        let renderer = self.renderer.as_mut().expect("created above");
        let data = &mut state.scene.data;
        let rgb = renderer.rgb(data, model.camera_id("third_person")?, RGB_SIZE.0, RGB_SIZE.1)?;
        let depth = renderer.depth(data, model.camera_id("head_depth")?, DEPTH_SIDE, DEPTH_SIDE)?;
        let mut frame = RgbImage::new((RGB_SIZE.0 + DEPTH_SIDE) as u32, RGB_SIZE.1 as u32);
        image::imageops::replace(&mut frame, &rgb, 0, 0);
        for (i, metres) in depth.metres.iter().enumerate() {
            // Near is bright, as depth images are usually shown.
            let level = (255.0 * (1.0 - metres.clamp(0.0, MAX_DEPTH) / MAX_DEPTH)) as u8;
            frame.put_pixel((RGB_SIZE.0 + i % DEPTH_SIDE) as u32, (i / DEPTH_SIDE) as u32, Rgb([level; 3]));
        }
        self.frames.push(frame);
        Ok(())
    }

    pub fn frames(&self) -> usize {
        self.frames.len()
    }

    /// Writes the frames as a looping GIF at the episode's own pace, atomically.
    pub fn write_gif(&self, path: &Path) -> Result<(), crate::io::IoError> {
        let fail = |e: image::ImageError| crate::io::IoError::Encode { path: path.to_path_buf(), message: e.to_string() };
        let mut bytes = Vec::new();
        {
            let mut encoder = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, 10);
            encoder.set_repeat(image::codecs::gif::Repeat::Infinite).map_err(fail)?;
            let delay = image::Delay::from_numer_denom_ms(1000 * self.every as u32, 30);
            for frame in &self.frames {
                let rgba = image::DynamicImage::ImageRgb8(frame.clone()).into_rgba8();
                encoder.encode_frame(image::Frame::from_parts(rgba, 0, 0, delay)).map_err(fail)?;
            }
        }
        crate::io::write_atomic(path, &bytes)
    }
}
