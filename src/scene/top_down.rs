//! A top-down picture of an apartment: navigable cells, cells cut off from the main island,
//! furniture and wall footprints, receptacle surfaces, handles, and optionally marked points.

use image::{Rgb, RgbImage};

use super::apartment::Apartment;
use super::navgrid::Rect;

/// Pixels per grid cell (a cell is 5 cm, so 80 px per metre).
const SCALE: u32 = 4;

const BLOCKED: Rgb<u8> = Rgb([70, 70, 76]);
const NAVIGABLE: Rgb<u8> = Rgb([236, 236, 228]);
const STRANDED: Rgb<u8> = Rgb([232, 196, 80]);
const FOOTPRINT: Rgb<u8> = Rgb([150, 130, 110]);
const WALL: Rgb<u8> = Rgb([20, 20, 20]);
const RECEPTACLE: Rgb<u8> = Rgb([80, 160, 90]);
const HANDLE: Rgb<u8> = Rgb([200, 50, 200]);

fn fill_rect(image: &mut RgbImage, apartment: &Apartment, rect: &Rect, color: Rgb<u8>) {
    let grid = &apartment.grid;
    for row in 0..grid.rows {
        for col in 0..grid.cols {
            let [x, y] = grid.center((col, row));
            if rect.distance(x, y) == 0.0 {
                fill_cell(image, grid.rows, (col, row), color);
            }
        }
    }
}

fn fill_cell(image: &mut RgbImage, rows: usize, (col, row): (usize, usize), color: Rgb<u8>) {
    // Image rows run top-down, grid rows bottom-up (north is up).
    let top = (rows - 1 - row) as u32 * SCALE;
    for dy in 0..SCALE {
        for dx in 0..SCALE {
            image.put_pixel(col as u32 * SCALE + dx, top + dy, color);
        }
    }
}

/// The map; `marks` are world (x, y) points drawn as coloured dots (robot start, targets…).
pub fn top_down_map(apartment: &Apartment, marks: &[([f64; 2], [u8; 3])]) -> RgbImage {
    let grid = &apartment.grid;
    let mut image =
        RgbImage::from_pixel(grid.cols as u32 * SCALE, grid.rows as u32 * SCALE, BLOCKED);
    for row in 0..grid.rows {
        for col in 0..grid.cols {
            if grid.is_navigable((col, row)) {
                fill_cell(&mut image, grid.rows, (col, row), NAVIGABLE);
            } else if grid.is_stranded((col, row)) {
                fill_cell(&mut image, grid.rows, (col, row), STRANDED);
            }
        }
    }
    for placement in &apartment.furniture {
        fill_rect(&mut image, apartment, &placement.footprint(), FOOTPRINT);
    }
    for wall in &apartment.walls {
        fill_rect(&mut image, apartment, wall, WALL);
    }
    for receptacle in &apartment.receptacles {
        let frame = receptacle.body_frame;
        let c = frame * nalgebra::Point3::from(receptacle.shape.center);
        let h = receptacle.shape.half_extents;
        let heading = frame.rotation * nalgebra::Vector3::x();
        let rect = Rect {
            x: c.x,
            y: c.y,
            yaw: heading.y.atan2(heading.x),
            half: [h.x, h.y],
        };
        fill_rect(&mut image, apartment, &rect, RECEPTACLE);
    }
    let dot = |image: &mut RgbImage, x: f64, y: f64, radius: f64, color: Rgb<u8>| {
        for cell in grid_cells_near(apartment, x, y, radius) {
            fill_cell(image, grid.rows, cell, color);
        }
    };
    for articulation in &apartment.articulations {
        let t = articulation.handle_frame.translation.vector;
        dot(&mut image, t.x, t.y, 0.06, HANDLE);
    }
    for &([x, y], color) in marks {
        dot(&mut image, x, y, 0.12, Rgb(color));
    }
    image
}

fn grid_cells_near(apartment: &Apartment, x: f64, y: f64, radius: f64) -> Vec<(usize, usize)> {
    let grid = &apartment.grid;
    let mut cells = Vec::new();
    for row in 0..grid.rows {
        for col in 0..grid.cols {
            let [cx, cy] = grid.center((col, row));
            if (cx - x).hypot(cy - y) <= radius {
                cells.push((col, row));
            }
        }
    }
    cells
}
