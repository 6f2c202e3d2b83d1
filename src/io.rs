//! Writing result files atomically, and the image formats the tools produce.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::mujoco::DepthImage;

#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot encode {path}: {message}")]
    Encode { path: PathBuf, message: String },
}

/// Writes `bytes` to `path` so that readers see either the old file or the whole new one: the
/// bytes go to a temporary file in the same directory, are synced, then renamed over `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let fail = |source| IoError::Write {
        path: path.to_path_buf(),
        source,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(fail)?;
    let file_name = path
        .file_name()
        .ok_or_else(|| fail(std::io::Error::other("path has no file name")))?;
    let temporary = dir.join(format!(
        ".{}.tmp{}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let written = (|| {
        let mut file = std::fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&temporary, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    written.map_err(fail)
}

fn encode_png(
    path: &Path,
    width: u32,
    height: u32,
    pixels: &[u8],
    color: image::ExtendedColorType,
) -> Result<(), IoError> {
    let mut bytes = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut bytes),
        pixels,
        width,
        height,
        color,
    )
    .map_err(|e| IoError::Encode {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_atomic(path, &bytes)
}

/// An RGB image as PNG.
pub fn save_rgb_png(path: &Path, image: &image::RgbImage) -> Result<(), IoError> {
    encode_png(
        path,
        image.width(),
        image.height(),
        image.as_raw(),
        image::ExtendedColorType::Rgb8,
    )
}

/// An 8-bit grayscale image as PNG.
pub fn save_gray_png(path: &Path, image: &image::GrayImage) -> Result<(), IoError> {
    encode_png(path, image.width(), image.height(), image.as_raw(), image::ExtendedColorType::L8)
}

/// A depth image as a 16-bit grayscale PNG in millimetres (saturating at 65.535 m), the
/// convention of depth cameras and most datasets.
pub fn save_depth_png_millimetres(path: &Path, depth: &DepthImage) -> Result<(), IoError> {
    let mut bytes = Vec::with_capacity(depth.metres.len() * 2);
    for &m in &depth.metres {
        let millimetres = (m * 1000.0).round().clamp(0.0, u16::MAX as f32) as u16;
        bytes.extend_from_slice(&millimetres.to_be_bytes());
    }
    encode_png(
        path,
        depth.width as u32,
        depth.height as u32,
        &bytes,
        image::ExtendedColorType::L16,
    )
}

/// A depth image as a NumPy `.npy` array (float32, shape height × width, metres), loadable with
/// `numpy.load`, exact to the bit.
pub fn save_depth_npy(path: &Path, depth: &DepthImage) -> Result<(), IoError> {
    let mut header = format!(
        "{{'descr': '<f4', 'fortran_order': False, 'shape': ({}, {}), }}",
        depth.height, depth.width
    );
    // The magic, version, length and header are padded to a multiple of 64 bytes, ending in \n.
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let mut bytes = Vec::with_capacity(10 + header.len() + depth.metres.len() * 4);
    bytes.extend_from_slice(b"\x93NUMPY\x01\x00");
    bytes.extend_from_slice(&(header.len() as u16).to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for &m in &depth.metres {
        bytes.extend_from_slice(&m.to_le_bytes());
    }
    write_atomic(path, &bytes)
}
