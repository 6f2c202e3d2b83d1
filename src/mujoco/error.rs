//! Errors of the MuJoCo layer, and the physics warnings a step can raise.

use std::ffi::CStr;
use std::fmt;

use super::ffi;

/// Anything that can go wrong below the robot and scene layers.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    /// The model could not be loaded or compiled; `message` is MuJoCo's own text.
    #[error("cannot load MuJoCo model {source_name}: {message}")]
    Load {
        source_name: String,
        message: String,
    },
    /// A name that the model does not define.
    #[error("model {model} has no {kind} named \"{name}\"")]
    UnknownName {
        model: String,
        kind: &'static str,
        name: String,
    },
    /// An id outside the model's range for that kind of object.
    #[error("model {model} has no {kind} with id {id} (it has {count})")]
    BadId {
        model: String,
        kind: &'static str,
        id: usize,
        count: usize,
    },
    /// MuJoCo raised a fatal error (mju_error) inside `call`; the call was abandoned.
    #[error("MuJoCo error in {call}: {message}")]
    Engine { call: &'static str, message: String },
    /// A value the caller passed that MuJoCo must not see.
    #[error("invalid input to {call}: {message}")]
    InvalidInput { call: &'static str, message: String },
    /// OpenGL could not be set up or used for offscreen rendering.
    #[error("offscreen rendering: {0}")]
    Render(String),
}

impl MujocoError {
    /// The error MuJoCo raised in the guarded call that just returned 1 on this thread.
    pub(crate) fn engine(call: &'static str) -> Self {
        MujocoError::Engine {
            call,
            message: last_engine_message(),
        }
    }
}

/// The text of the last error MuJoCo raised on this thread.
pub(crate) fn last_engine_message() -> String {
    // SAFETY: guard.c keeps a NUL-terminated thread-local buffer alive for the thread's life.
    unsafe { CStr::from_ptr(ffi::m3_last_error()) }
        .to_string_lossy()
        .into_owned()
}

/// The kinds of MuJoCo's `mjtWarning`, in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WarningKind {
    /// (Near) singular inertia matrix.
    Inertia,
    /// More contacts than the contact buffer holds; some were dropped.
    ContactFull,
    /// More constraints than the buffer holds; some were dropped.
    ConstraintFull,
    /// More visual geoms than the scene holds.
    VisualGeomFull,
    /// NaN, Inf or huge value in qpos; MuJoCo reset the state.
    BadQpos,
    /// NaN, Inf or huge value in qvel; MuJoCo reset the state.
    BadQvel,
    /// NaN, Inf or huge value in qacc (the simulation diverged); MuJoCo reset the state.
    BadQacc,
    /// NaN, Inf or huge value in ctrl; MuJoCo did not apply the controls that step.
    BadCtrl,
}

impl WarningKind {
    pub const ALL: [WarningKind; 8] = [
        WarningKind::Inertia,
        WarningKind::ContactFull,
        WarningKind::ConstraintFull,
        WarningKind::VisualGeomFull,
        WarningKind::BadQpos,
        WarningKind::BadQvel,
        WarningKind::BadQacc,
        WarningKind::BadCtrl,
    ];

    /// True where MuJoCo threw the state away (reset it) because it was no longer finite.
    pub fn reset_the_state(self) -> bool {
        matches!(
            self,
            WarningKind::BadQpos | WarningKind::BadQvel | WarningKind::BadQacc
        )
    }

    /// Whether the warning's info value is a degree of freedom.
    fn info_is_dof(self) -> bool {
        matches!(self, WarningKind::Inertia | WarningKind::BadQpos | WarningKind::BadQvel | WarningKind::BadQacc)
    }

    fn describe(self) -> &'static str {
        match self {
            WarningKind::Inertia => "singular inertia matrix at dof",
            WarningKind::ContactFull => "contact buffer full, contacts dropped; ncon",
            WarningKind::ConstraintFull => "constraint buffer full; nefc",
            WarningKind::VisualGeomFull => "visual geom buffer full; ngeom",
            WarningKind::BadQpos => "bad qpos (state reset) at dof",
            WarningKind::BadQvel => "bad qvel (state reset) at dof",
            WarningKind::BadQacc => "bad qacc, simulation unstable (state reset) at dof",
            WarningKind::BadCtrl => "bad ctrl (NaN, Inf or huge) at actuator",
        }
    }
}

/// One kind of warning raised by a step, with MuJoCo's info value (a dof or actuator index, or a
/// buffer size) from its last occurrence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PhysicsWarning {
    pub kind: WarningKind,
    pub info: i32,
    /// How many times it was raised during the call.
    pub times: u32,
}

impl fmt::Display for PhysicsWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} {}", self.kind.describe(), self.info)?;
        if self.times > 1 {
            write!(f, " ({} times)", self.times)?;
        }
        Ok(())
    }
}

/// The warnings raised by one call to `step` or `forward`: empty when all went well.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Warnings(pub(crate) Vec<PhysicsWarning>);

impl Warnings {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    pub fn iter(&self) -> impl Iterator<Item = &PhysicsWarning> {
        self.0.iter()
    }

    pub fn contains(&self, kind: WarningKind) -> bool {
        self.0.iter().any(|w| w.kind == kind)
    }

    /// The warnings as [`fmt::Display`] writes them, each dof followed by the name of the body
    /// it moves: what diverged.
    pub fn naming_bodies(&self, model: &super::Model) -> String {
        let named: Vec<String> = self
            .0
            .iter()
            .map(|w| {
                let body = (w.kind.info_is_dof() && w.info >= 0)
                    .then(|| model.dof_body(w.info as usize).ok())
                    .flatten()
                    .and_then(|b| model.name(super::ObjKind::Body, b));
                match body {
                    Some(name) => format!("{w} ({name})"),
                    None => w.to_string(),
                }
            })
            .collect();
        named.join("; ")
    }

    /// True where MuJoCo reset the state during the call: the episode should end.
    pub fn reset_the_state(&self) -> bool {
        self.0.iter().any(|w| w.kind.reset_the_state())
    }
}

impl fmt::Display for Warnings {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, w) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{w}")?;
        }
        Ok(())
    }
}
