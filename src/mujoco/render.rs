//! Offscreen rendering of depth and RGB images from a model's cameras.
//!
//! One [`Renderer`] per thread: it owns a GL context (see [`super::gl`]), MuJoCo's mjrContext
//! (GPU-side copies of the model's meshes and textures) and an mjvScene. It is deliberately not
//! `Send`: an OpenGL context belongs to the thread that made it current.

use std::marker::PhantomData;
use std::sync::Arc;

use super::data::Data;
use super::error::MujocoError;
use super::ffi;
use super::gl::{GlBackend, GlContext};
use super::model::{Model, ObjKind};

/// A depth image in metres, rows from top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    pub width: usize,
    pub height: usize,
    /// Distance along the camera's viewing axis (z-depth), metres; `far` where nothing was hit.
    pub metres: Vec<f32>,
}

impl DepthImage {
    /// Depth at column `x`, row `y` (row 0 is the top of the image).
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.metres[y * self.width + x]
    }
}

/// An RGB image, 3 bytes per pixel, rows from top to bottom.
pub type RgbImage = image::RgbImage;

/// Which kind of picture a render is for: depth turns off everything that costs time and does
/// not change depth (shadows, reflections, skybox, textures).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Depth,
    Color,
}

pub struct Renderer {
    model: Arc<Model>,
    gl: GlContext,
    context: Box<ffi::mjrContext>,
    scene: Box<ffi::mjvScene>,
    option: ffi::mjvOption,
    camera: ffi::mjvCamera,
    /// Size of the offscreen buffer; a larger request rebuilds the context.
    capacity: (usize, usize),
    depth_buffer: Vec<f32>,
    rgb_buffer: Vec<u8>,
    _not_send: PhantomData<*const ()>,
}

impl Renderer {
    /// A renderer for `model` on the calling thread, using the GL backend that `MUJOCO_GL`
    /// names (OSMesa by default).
    pub fn new(model: &Arc<Model>) -> Result<Renderer, MujocoError> {
        Self::with_backend(model, GlBackend::from_env()?)
    }

    pub fn with_backend(model: &Arc<Model>, backend: GlBackend) -> Result<Renderer, MujocoError> {
        super::model::install_handlers();
        let gl = GlContext::new(backend)?;
        // SAFETY: these are plain C structs that MuJoCo's default functions initialise.
        let mut scene: Box<ffi::mjvScene> = Box::default();
        let mut option = ffi::mjvOption::default();
        let mut camera = ffi::mjvCamera::default();
        let mut context: Box<ffi::mjrContext> = Box::default();
        unsafe {
            ffi::mjv_defaultScene(scene.as_mut());
            ffi::mjv_defaultOption(&mut option);
            ffi::mjv_defaultCamera(&mut camera);
            ffi::mjr_defaultContext(context.as_mut());
            let maxgeom = (model.ngeom() + 1000) as i32;
            if ffi::m3_make_scene(model.as_ptr(), scene.as_mut(), maxgeom) != 0 {
                return Err(MujocoError::engine("mjv_makeScene"));
            }
        }
        let mut renderer = Renderer {
            model: Arc::clone(model),
            gl,
            context,
            scene,
            option,
            camera,
            capacity: (0, 0),
            depth_buffer: Vec::new(),
            rgb_buffer: Vec::new(),
            _not_send: PhantomData,
        };
        renderer.ensure_capacity(128, 128)?;
        Ok(renderer)
    }

    pub fn backend(&self) -> GlBackend {
        self.gl.backend()
    }

    /// (Re)builds the mjrContext so that its offscreen buffer holds `width × height`.
    fn ensure_capacity(&mut self, width: usize, height: usize) -> Result<(), MujocoError> {
        if width <= self.capacity.0 && height <= self.capacity.1 {
            return Ok(());
        }
        let (w, h) = (width.max(self.capacity.0), height.max(self.capacity.1));
        self.gl.make_current()?;
        // mjr_makeContext sizes the offscreen buffer from the model's visual settings. The model
        // is shared and immutable, so hand MuJoCo a shallow copy of the mjModel struct (same
        // array pointers) with the settings that rendering here needs: the buffer size, no
        // multisampling, and coarser tessellation of the built-in shapes. llvmpipe's time goes
        // to vertices: 16 slices and 8 stacks (MuJoCo's default 28 and 16) and one quad per box
        // face (default 4) cut a 128×128 depth frame from 2.8 to 1.0 ms here, while a cylinder
        // of radius r is off by at most r·(1 − cos(π/16)) ≈ 2% of r.
        // SAFETY: a bitwise copy of a plain C struct; the original outlives the call and the copy
        // is never freed (it owns nothing).
        let mut settings: ffi::mjModel = unsafe { std::ptr::read(self.model.as_ptr()) };
        settings.vis.global.offwidth = w as i32;
        settings.vis.global.offheight = h as i32;
        settings.vis.quality.offsamples = 0;
        settings.vis.quality.numslices = 16;
        settings.vis.quality.numstacks = 8;
        settings.vis.quality.numquads = 1;
        // Shadows in RGB frames: a 1024² shadow map instead of 4096² (21 → 7 ms per 256² frame).
        settings.vis.quality.shadowsize = 1024;
        // SAFETY: the context was freed-or-default; GL is current on this thread.
        unsafe {
            ffi::mjr_freeContext(self.context.as_mut());
            ffi::mjr_defaultContext(self.context.as_mut());
            if ffi::m3_make_context(
                &settings,
                self.context.as_mut(),
                ffi::mjFONTSCALE_100 as i32,
            ) != 0
            {
                return Err(MujocoError::engine("mjr_makeContext"));
            }
        }
        if self.context.offWidth < w as i32 || self.context.offHeight < h as i32 {
            return Err(MujocoError::Render(format!(
                "offscreen buffer is {}×{}, {w}×{h} was asked for",
                self.context.offWidth, self.context.offHeight
            )));
        }
        self.capacity = (w, h);
        Ok(())
    }

    fn draw(
        &mut self,
        data: &mut Data,
        camera_id: usize,
        width: usize,
        height: usize,
        mode: Mode,
    ) -> Result<ffi::mjrRect, MujocoError> {
        if !Arc::ptr_eq(data.model(), &self.model) {
            return Err(MujocoError::InvalidInput {
                call: "render",
                message: "the Data belongs to a different model than the renderer".into(),
            });
        }
        self.model.check_id(ObjKind::Camera, camera_id)?;
        if width == 0 || height == 0 {
            return Err(MujocoError::InvalidInput {
                call: "render",
                message: format!("image size {width}×{height}"),
            });
        }
        self.ensure_capacity(width, height)?;
        self.gl.make_current()?;
        self.camera.type_ = ffi::mjCAMERA_FIXED as i32;
        self.camera.fixedcamid = camera_id as i32;
        let depth = mode == Mode::Depth;
        for flag in [ffi::mjRND_SHADOW, ffi::mjRND_REFLECTION, ffi::mjRND_SKYBOX] {
            self.scene.flags[flag as usize] = u8::from(!depth);
        }
        // SAFETY: model, data, option, camera and scene are valid and belong together.
        if unsafe {
            ffi::m3_update_scene(
                self.model.as_ptr(),
                data.as_mut_ptr(),
                &self.option,
                &mut self.camera,
                self.scene.as_mut(),
            )
        } != 0
        {
            return Err(MujocoError::engine("mjv_updateScene"));
        }
        if depth {
            // SAFETY: the scene's first ngeom entries are initialised by mjv_updateScene.
            let geoms = unsafe {
                std::slice::from_raw_parts_mut(self.scene.geoms, self.scene.ngeom as usize)
            };
            for geom in geoms {
                geom.texid = -1;
            }
            // Lighting does not change depth; without lights llvmpipe shades far less.
            self.scene.nlight = 0;
        }
        Ok(ffi::mjrRect {
            left: 0,
            bottom: 0,
            width: width as i32,
            height: height as i32,
        })
    }

    /// Metric depth from camera `camera_id` at `width × height`.
    pub fn depth(
        &mut self,
        data: &mut Data,
        camera_id: usize,
        width: usize,
        height: usize,
    ) -> Result<DepthImage, MujocoError> {
        let mut metres = vec![0.0; width * height];
        self.depth_into(data, camera_id, width, height, &mut metres)?;
        Ok(DepthImage {
            width,
            height,
            metres,
        })
    }

    /// Like [`Renderer::depth`], into a caller's buffer of `width × height` (no allocation).
    pub fn depth_into(
        &mut self,
        data: &mut Data,
        camera_id: usize,
        width: usize,
        height: usize,
        out: &mut [f32],
    ) -> Result<(), MujocoError> {
        if out.len() != width * height {
            return Err(MujocoError::InvalidInput {
                call: "depth_into",
                message: format!(
                    "buffer holds {} values, {width}×{height} needs {}",
                    out.len(),
                    width * height
                ),
            });
        }
        let viewport = self.draw(data, camera_id, width, height, Mode::Depth)?;
        self.depth_buffer.resize(width * height, 0.0);
        // SAFETY: GL is current; the buffer holds width × height floats.
        if unsafe {
            ffi::m3_render(
                viewport,
                self.scene.as_mut(),
                self.context.as_ref(),
                std::ptr::null_mut(),
                self.depth_buffer.as_mut_ptr(),
            )
        } != 0
        {
            return Err(MujocoError::engine("mjr_render"));
        }
        // The depth buffer holds z in [0, 1] of a perspective projection between the near and
        // far planes; invert it to metres, flipping rows (OpenGL's come bottom-up).
        let m = self.model.raw();
        let extent = m.stat.extent as f32;
        let near = m.vis.map.znear * extent;
        let far = m.vis.map.zfar * extent;
        for (row, target) in out.chunks_exact_mut(width).enumerate() {
            let source = &self.depth_buffer[(height - 1 - row) * width..][..width];
            for (t, &z) in target.iter_mut().zip(source) {
                *t = near / (1.0 - z * (1.0 - near / far));
            }
        }
        Ok(())
    }

    /// An RGB picture from camera `camera_id`, with shadows, reflections and textures.
    pub fn rgb(
        &mut self,
        data: &mut Data,
        camera_id: usize,
        width: usize,
        height: usize,
    ) -> Result<RgbImage, MujocoError> {
        let viewport = self.draw(data, camera_id, width, height, Mode::Color)?;
        self.rgb_buffer.resize(width * height * 3, 0);
        // SAFETY: GL is current; the buffer holds width × height × 3 bytes.
        if unsafe {
            ffi::m3_render(
                viewport,
                self.scene.as_mut(),
                self.context.as_ref(),
                self.rgb_buffer.as_mut_ptr(),
                std::ptr::null_mut(),
            )
        } != 0
        {
            return Err(MujocoError::engine("mjr_render"));
        }
        let stride = width * 3;
        let mut flipped = Vec::with_capacity(self.rgb_buffer.len());
        for row in self.rgb_buffer.chunks_exact(stride).rev() {
            flipped.extend_from_slice(row);
        }
        Ok(RgbImage::from_raw(width as u32, height as u32, flipped)
            .expect("buffer sized width × height × 3"))
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // The mjrContext's GL objects must be freed with its context current.
        let current = self.gl.make_current().is_ok();
        // SAFETY: scene and context were made by MuJoCo and are freed once.
        unsafe {
            if current {
                ffi::mjr_freeContext(self.context.as_mut());
            }
            ffi::mjv_freeScene(self.scene.as_mut());
        }
    }
}
