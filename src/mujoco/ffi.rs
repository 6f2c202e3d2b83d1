//! Raw bindings: bindgen's output for `<mujoco/mujoco.h>` plus the guarded calls of `guard.c`.
//!
//! Everything here is `unsafe` to call. The rest of the crate goes through [`super::Model`],
//! [`super::Data`] and [`super::Renderer`]; benchmarks use these to measure the wrapper's cost.

#![allow(
    non_upper_case_globals,
    non_camel_case_types,
    non_snake_case,
    dead_code
)]
#![allow(clippy::all, unsafe_op_in_unsafe_fn, improper_ctypes)]

include!(concat!(env!("OUT_DIR"), "/mujoco_bindings.rs"));

use std::os::raw::{c_char, c_int, c_uchar, c_ulong};

// Each guarded call returns 0 when MuJoCo finished and 1 when it raised an error, whose text
// `m3_last_error` then holds (per thread).
unsafe extern "C" {
    pub fn m3_install_handlers();
    pub fn m3_last_error() -> *const c_char;
    pub fn m3_last_warning() -> *const c_char;
    pub fn m3_warning_count() -> c_ulong;
    pub fn m3_load_xml(
        filename: *const c_char,
        vfs: *const mjVFS,
        error: *mut c_char,
        error_size: c_int,
        out: *mut *mut mjModel,
    ) -> c_int;
    pub fn m3_make_data(m: *const mjModel, out: *mut *mut mjData) -> c_int;
    pub fn m3_step(m: *const mjModel, d: *mut mjData) -> c_int;
    pub fn m3_forward(m: *const mjModel, d: *mut mjData) -> c_int;
    pub fn m3_kinematics(m: *const mjModel, d: *mut mjData) -> c_int;
    pub fn m3_reset_data(m: *const mjModel, d: *mut mjData) -> c_int;
    pub fn m3_make_context(m: *const mjModel, con: *mut mjrContext, fontscale: c_int) -> c_int;
    pub fn m3_make_scene(m: *const mjModel, scn: *mut mjvScene, maxgeom: c_int) -> c_int;
    pub fn m3_update_scene(
        m: *const mjModel,
        d: *mut mjData,
        opt: *const mjvOption,
        cam: *mut mjvCamera,
        scn: *mut mjvScene,
    ) -> c_int;
    pub fn m3_update_camera(m: *const mjModel, d: *mut mjData, cam: *mut mjvCamera, scn: *mut mjvScene) -> c_int;
    pub fn m3_draw(viewport: mjrRect, scn: *mut mjvScene, con: *const mjrContext) -> c_int;
    pub fn m3_read_pixels(rgb: *mut c_uchar, depth: *mut f32, viewport: mjrRect, con: *const mjrContext) -> c_int;
}
