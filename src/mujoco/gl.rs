//! Headless OpenGL contexts for MuJoCo's renderer: OSMesa (default) or EGL (`MUJOCO_GL=egl`).
//!
//! MuJoCo's GL loader looks once per process, among the libraries loaded globally, for
//! `eglGetProcAddress`, then `OSMesaGetProcAddress`. With both loaded, OSMesa rendering fails.
//! So neither is linked: the chosen one is `dlopen`ed with RTLD_GLOBAL at the first context, and
//! the choice holds for the process's life.

use std::cell::Cell;
use std::ffi::c_void;
use std::sync::OnceLock;

use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW, Symbol};

use super::error::MujocoError;

/// Which library provides the OpenGL context.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlBackend {
    /// Mesa's off-screen software renderer (llvmpipe): works everywhere, no GPU needed.
    OsMesa,
    /// EGL without a display: Mesa's surfaceless platform, or a GPU driver's EGL device.
    Egl,
}

impl GlBackend {
    /// The backend named by `MUJOCO_GL` (as MuJoCo's Python bindings read it); OSMesa if unset.
    pub fn from_env() -> Result<GlBackend, MujocoError> {
        match std::env::var("MUJOCO_GL")
            .ok()
            .as_deref()
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            None | Some("") | Some("osmesa") => Ok(GlBackend::OsMesa),
            Some("egl") => Ok(GlBackend::Egl),
            Some(other) => Err(MujocoError::Render(format!(
                "MUJOCO_GL={other} is not supported headless: use osmesa or egl"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            GlBackend::OsMesa => "osmesa",
            GlBackend::Egl => "egl",
        }
    }
}

const GL_UNSIGNED_BYTE: u32 = 0x1401;
const OSMESA_RGBA: u32 = 0x1908;

const EGL_NONE: i32 = 0x3038;
const EGL_SURFACE_TYPE: i32 = 0x3033;
const EGL_PBUFFER_BIT: i32 = 0x0001;
const EGL_RENDERABLE_TYPE: i32 = 0x3040;
const EGL_OPENGL_BIT: i32 = 0x0008;
const EGL_RED_SIZE: i32 = 0x3024;
const EGL_GREEN_SIZE: i32 = 0x3023;
const EGL_BLUE_SIZE: i32 = 0x3022;
const EGL_ALPHA_SIZE: i32 = 0x3021;
const EGL_DEPTH_SIZE: i32 = 0x3025;
const EGL_STENCIL_SIZE: i32 = 0x3026;
const EGL_OPENGL_API: u32 = 0x30A2;
const EGL_PLATFORM_SURFACELESS_MESA: u32 = 0x31DD;
const EGL_PLATFORM_DEVICE_EXT: u32 = 0x313F;

type OsMesaCreateContextExt = unsafe extern "C" fn(u32, i32, i32, i32, *mut c_void) -> *mut c_void;
type OsMesaMakeCurrent = unsafe extern "C" fn(*mut c_void, *mut c_void, u32, i32, i32) -> u8;
type OsMesaDestroyContext = unsafe extern "C" fn(*mut c_void);

type EglGetProcAddress = unsafe extern "C" fn(*const i8) -> *mut c_void;
type EglGetPlatformDisplay = unsafe extern "C" fn(u32, *mut c_void, *const isize) -> *mut c_void;
type EglQueryDevices = unsafe extern "C" fn(i32, *mut *mut c_void, *mut i32) -> u32;
type EglInitialize = unsafe extern "C" fn(*mut c_void, *mut i32, *mut i32) -> u32;
type EglChooseConfig =
    unsafe extern "C" fn(*mut c_void, *const i32, *mut *mut c_void, i32, *mut i32) -> u32;
type EglBindApi = unsafe extern "C" fn(u32) -> u32;
type EglCreateContext =
    unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_void, *const i32) -> *mut c_void;
type EglMakeCurrent =
    unsafe extern "C" fn(*mut c_void, *mut c_void, *mut c_void, *mut c_void) -> u32;
type EglDestroyContext = unsafe extern "C" fn(*mut c_void, *mut c_void) -> u32;
type EglGetError = unsafe extern "C" fn() -> i32;

/// The loaded backend library, kept for the process's life.
struct Loaded {
    backend: GlBackend,
    library: Library,
}

static LOADED: OnceLock<Result<Loaded, String>> = OnceLock::new();

fn loaded(wanted: GlBackend) -> Result<&'static Library, MujocoError> {
    let loaded = LOADED.get_or_init(|| {
        // llvmpipe splits each frame over helper threads; for 128×128 frames the hand-offs cost
        // more than they save (0.8 against 1.0 ms per depth frame here), and with one renderer
        // per environment thread the helpers only fight them. Mesa reads this when the first
        // context is made; a value the user set is kept.
        if std::env::var_os("LP_NUM_THREADS").is_none() {
            // SAFETY: runs once, before any GL library is loaded, inside the OnceLock; nothing in
            // this crate reads the environment concurrently.
            unsafe { std::env::set_var("LP_NUM_THREADS", "0") };
        }
        let names: &[&str] = match wanted {
            GlBackend::OsMesa => &["libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"],
            GlBackend::Egl => &["libEGL.so.1", "libEGL.so"],
        };
        let mut last_error = String::new();
        for name in names {
            // SAFETY: loading a system GL library runs its initialisers, which is what it is for.
            match unsafe { Library::open(Some(*name), RTLD_NOW | RTLD_GLOBAL) } {
                Ok(library) => {
                    return Ok(Loaded {
                        backend: wanted,
                        library,
                    });
                }
                Err(e) => last_error = e.to_string(),
            }
        }
        let package = match wanted {
            GlBackend::OsMesa => "libosmesa6",
            GlBackend::Egl => "libegl1 libegl-mesa0 libgl1-mesa-dri",
        };
        Err(format!(
            "cannot load {} ({last_error}); install it with: apt-get install -y {package}",
            names[0]
        ))
    });
    match loaded {
        Ok(l) if l.backend == wanted => Ok(&l.library),
        Ok(l) => Err(MujocoError::Render(format!(
            "this process already renders with {}; one process can use only one GL backend",
            l.backend.name()
        ))),
        Err(e) => Err(MujocoError::Render(e.clone())),
    }
}

fn symbol<T>(library: &'static Library, name: &str) -> Result<Symbol<T>, MujocoError> {
    // SAFETY: each call site names the symbol with its C signature.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map_err(|e| MujocoError::Render(format!("GL library lacks {name}: {e}")))
}

thread_local! {
    /// The context current on this thread, so that repeated renders skip MakeCurrent.
    static CURRENT: Cell<*mut c_void> = const { Cell::new(std::ptr::null_mut()) };
}

/// One OpenGL context, owned by the thread that made it.
pub(crate) struct GlContext {
    backend: GlBackend,
    library: &'static Library,
    context: *mut c_void,
    /// OSMesa needs a default framebuffer even though MuJoCo draws into its own offscreen one.
    osmesa_buffer: Vec<u8>,
    egl_display: *mut c_void,
}

const OSMESA_BUFFER_SIDE: i32 = 16;

impl GlContext {
    pub(crate) fn new(backend: GlBackend) -> Result<GlContext, MujocoError> {
        let library = loaded(backend)?;
        let mut context = GlContext {
            backend,
            library,
            context: std::ptr::null_mut(),
            osmesa_buffer: Vec::new(),
            egl_display: std::ptr::null_mut(),
        };
        match backend {
            GlBackend::OsMesa => context.create_osmesa()?,
            GlBackend::Egl => context.create_egl()?,
        }
        context.make_current()?;
        Ok(context)
    }

    pub(crate) fn backend(&self) -> GlBackend {
        self.backend
    }

    fn create_osmesa(&mut self) -> Result<(), MujocoError> {
        let create: Symbol<OsMesaCreateContextExt> =
            symbol(self.library, "OSMesaCreateContextExt")?;
        // SAFETY: RGBA context, 24-bit depth, 8-bit stencil, no accumulation buffer, no sharing.
        self.context = unsafe { create(OSMESA_RGBA, 24, 8, 0, std::ptr::null_mut()) };
        if self.context.is_null() {
            return Err(MujocoError::Render("OSMesaCreateContextExt failed".into()));
        }
        self.osmesa_buffer = vec![0; (OSMESA_BUFFER_SIDE * OSMESA_BUFFER_SIDE * 4) as usize];
        Ok(())
    }

    fn create_egl(&mut self) -> Result<(), MujocoError> {
        let get_error: Symbol<EglGetError> = symbol(self.library, "eglGetError")?;
        let display = self.egl_display()?;
        let choose: Symbol<EglChooseConfig> = symbol(self.library, "eglChooseConfig")?;
        let attributes = [
            EGL_SURFACE_TYPE,
            EGL_PBUFFER_BIT,
            EGL_RENDERABLE_TYPE,
            EGL_OPENGL_BIT,
            EGL_RED_SIZE,
            8,
            EGL_GREEN_SIZE,
            8,
            EGL_BLUE_SIZE,
            8,
            EGL_ALPHA_SIZE,
            8,
            EGL_DEPTH_SIZE,
            24,
            EGL_STENCIL_SIZE,
            8,
            EGL_NONE,
        ];
        let mut config = std::ptr::null_mut();
        let mut count = 0;
        // SAFETY: initialised display, NONE-terminated attribute list, room for one config.
        if unsafe { choose(display, attributes.as_ptr(), &mut config, 1, &mut count) } == 0
            || count < 1
        {
            return Err(MujocoError::Render(format!(
                "eglChooseConfig found no config (error {:#x})",
                unsafe { get_error() }
            )));
        }
        let bind: Symbol<EglBindApi> = symbol(self.library, "eglBindAPI")?;
        // SAFETY: plain EGL call.
        if unsafe { bind(EGL_OPENGL_API) } == 0 {
            return Err(MujocoError::Render(
                "eglBindAPI(EGL_OPENGL_API) failed".into(),
            ));
        }
        let create: Symbol<EglCreateContext> = symbol(self.library, "eglCreateContext")?;
        // SAFETY: display and config from above; no share context; default attributes.
        self.context =
            unsafe { create(display, config, std::ptr::null_mut(), [EGL_NONE].as_ptr()) };
        if self.context.is_null() {
            return Err(MujocoError::Render(format!(
                "eglCreateContext failed (error {:#x})",
                unsafe { get_error() }
            )));
        }
        self.egl_display = display;
        Ok(())
    }

    /// An initialised EGL display with no window system: Mesa's surfaceless platform where it
    /// exists, else the first EGL device that initialises (how GPU drivers offer headless EGL).
    fn egl_display(&self) -> Result<*mut c_void, MujocoError> {
        let get_display: Symbol<EglGetPlatformDisplay> =
            symbol(self.library, "eglGetPlatformDisplay")?;
        let initialize: Symbol<EglInitialize> = symbol(self.library, "eglInitialize")?;
        let init = |display: *mut c_void| {
            let (mut major, mut minor) = (0, 0);
            // SAFETY: display comes from eglGetPlatformDisplay (or is null, which fails cleanly).
            !display.is_null() && unsafe { initialize(display, &mut major, &mut minor) } != 0
        };
        let no_attributes = [EGL_NONE as isize];
        // SAFETY: EGL_DEFAULT_DISPLAY (null) on the surfaceless platform.
        let surfaceless = unsafe {
            get_display(
                EGL_PLATFORM_SURFACELESS_MESA,
                std::ptr::null_mut(),
                no_attributes.as_ptr(),
            )
        };
        if init(surfaceless) {
            return Ok(surfaceless);
        }
        let get_proc: Symbol<EglGetProcAddress> = symbol(self.library, "eglGetProcAddress")?;
        // SAFETY: NUL-terminated name; the result is null or eglQueryDevicesEXT.
        let query = unsafe { get_proc(c"eglQueryDevicesEXT".as_ptr()) };
        if !query.is_null() {
            // SAFETY: the pointer is eglQueryDevicesEXT, whose signature EglQueryDevices names.
            let query: EglQueryDevices = unsafe { std::mem::transmute(query) };
            let mut devices = [std::ptr::null_mut(); 16];
            let mut count = 0;
            // SAFETY: room for 16 devices.
            if unsafe { query(devices.len() as i32, devices.as_mut_ptr(), &mut count) } != 0 {
                for &device in &devices[..count.max(0) as usize] {
                    // SAFETY: a device handle from eglQueryDevicesEXT.
                    let display = unsafe {
                        get_display(EGL_PLATFORM_DEVICE_EXT, device, no_attributes.as_ptr())
                    };
                    if init(display) {
                        return Ok(display);
                    }
                }
            }
        }
        Err(MujocoError::Render(
            "EGL has neither a surfaceless platform nor a usable device; install libegl-mesa0 libgl1-mesa-dri, or use MUJOCO_GL=osmesa".into(),
        ))
    }

    /// Makes this context current on the calling thread (skipped when it already is).
    pub(crate) fn make_current(&mut self) -> Result<(), MujocoError> {
        if CURRENT.get() == self.context {
            return Ok(());
        }
        let ok = match self.backend {
            GlBackend::OsMesa => {
                let make: Symbol<OsMesaMakeCurrent> = symbol(self.library, "OSMesaMakeCurrent")?;
                // SAFETY: the buffer holds SIDE×SIDE RGBA bytes and lives as long as the context.
                unsafe {
                    make(
                        self.context,
                        self.osmesa_buffer.as_mut_ptr().cast(),
                        GL_UNSIGNED_BYTE,
                        OSMESA_BUFFER_SIDE,
                        OSMESA_BUFFER_SIDE,
                    ) != 0
                }
            }
            GlBackend::Egl => {
                let make: Symbol<EglMakeCurrent> = symbol(self.library, "eglMakeCurrent")?;
                let none = std::ptr::null_mut();
                // SAFETY: surfaceless current context (EGL_KHR_surfaceless_context).
                unsafe { make(self.egl_display, none, none, self.context) != 0 }
            }
        };
        if !ok {
            return Err(MujocoError::Render(format!(
                "cannot make the {} context current",
                self.backend.name()
            )));
        }
        CURRENT.set(self.context);
        Ok(())
    }
}

impl Drop for GlContext {
    fn drop(&mut self) {
        if CURRENT.get() == self.context {
            CURRENT.set(std::ptr::null_mut());
        }
        match self.backend {
            GlBackend::OsMesa => {
                if let Ok(destroy) =
                    symbol::<OsMesaDestroyContext>(self.library, "OSMesaDestroyContext")
                {
                    // SAFETY: the context was made by OSMesaCreateContextExt and is destroyed once.
                    unsafe { destroy(self.context) };
                }
            }
            GlBackend::Egl => {
                let make = symbol::<EglMakeCurrent>(self.library, "eglMakeCurrent");
                let destroy = symbol::<EglDestroyContext>(self.library, "eglDestroyContext");
                if let (Ok(make), Ok(destroy)) = (make, destroy) {
                    let none = std::ptr::null_mut();
                    // SAFETY: release the context from this thread, then destroy it once.
                    unsafe {
                        make(self.egl_display, none, none, none);
                        destroy(self.egl_display, self.context);
                    }
                }
            }
        }
    }
}
