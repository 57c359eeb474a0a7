//! A picture of one training instance as the networks see it: the map
//! channels, the path label overlaid, and the expert polyline on top.

use std::path::Path;

use image::{Rgb, RgbImage};

use super::dataset::{DatasetError, read_instance};
use super::encode::{GRID, MAP_CHANNELS};

/// Pixels per grid cell.
const SCALE: u32 = 4;

/// Region colours of channels 1..=7.
const REGION: [[u8; 3]; 7] = [
    [230, 159, 0],
    [86, 180, 233],
    [0, 158, 115],
    [240, 228, 66],
    [0, 114, 178],
    [213, 94, 0],
    [204, 121, 167],
];

/// Draws instance `index` of the data set in `dir` (see the module docs):
/// free cells white, obstacles grey, regions in their channel's colour, the
/// start cell black, label cells tinted red, the expert path dark blue.
pub fn render_instance(dir: &Path, index: usize) -> Result<RgbImage, DatasetError> {
    let arrays = read_instance(dir, index)?;
    let get = |name: &str| {
        arrays.get(name).ok_or_else(|| DatasetError::File {
            path: dir.to_path_buf(),
            message: format!("instance {index} has no array '{name}'"),
        })
    };
    let map = get("map")?.to_f32();
    let mask = get("path")?.to_f32();
    let expert = get("expert")?.to_f32();
    let points = get("expert_points")?
        .to_f32()
        .first()
        .copied()
        .unwrap_or(0.0) as usize;
    let plane = GRID * GRID;
    if map.len() != MAP_CHANNELS * plane || mask.len() != plane {
        return Err(DatasetError::File {
            path: dir.to_path_buf(),
            message: format!("instance {index}: arrays of unexpected size"),
        });
    }
    let side = GRID as u32 * SCALE;
    let mut img = RgbImage::from_pixel(side, side, Rgb([255, 255, 255]));
    for k in 0..plane {
        let mut c = match map[k] {
            v if v > 0.5 => [110, 110, 110],
            v if v < -0.5 => [0, 0, 0],
            _ => [255, 255, 255],
        };
        for (ch, col) in REGION.iter().enumerate() {
            if map[(ch + 1) * plane + k] > 0.5 {
                c = *col;
            }
        }
        if mask[k] > 0.5 && map[k] > -0.5 {
            c = [(c[0] as u16 / 2 + 127) as u8, c[1] / 2, c[2] / 2];
        }
        let (row, col) = ((k / GRID) as u32, (k % GRID) as u32);
        for dy in 0..SCALE {
            for dx in 0..SCALE {
                img.put_pixel(col * SCALE + dx, row * SCALE + dy, Rgb(c));
            }
        }
    }
    // Expert path: workspace coordinates to pixels over the instance's
    // frame (a floor plan's shards store it; the published generator's is
    // the unit square).
    let frame = match arrays.get("frame").map(|f| f.to_f32()) {
        Some(f) if f.len() == 4 && f[2] > f[0] && f[3] > f[1] => f,
        _ => vec![0.0, 0.0, 1.0, 1.0],
    };
    let (fx, fy) = (frame[0], frame[1]);
    let (fw, fh) = (frame[2] - frame[0], frame[3] - frame[1]);
    let px = |x: f32, y: f32| {
        (
            (x - fx) / fw * side as f32,
            (1.0 - (y - fy) / fh) * side as f32,
        )
    };
    for j in 0..points.saturating_sub(1) {
        let (x0, y0) = px(expert[2 * j], expert[2 * j + 1]);
        let (x1, y1) = px(expert[2 * j + 2], expert[2 * j + 3]);
        let steps = ((x1 - x0).hypot(y1 - y0).ceil() as usize).max(1);
        for s in 0..=steps {
            let t = s as f32 / steps as f32;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dy in -1i32..=1 {
                for dx in -1i32..=1 {
                    let (u, v) = (x as i32 + dx, y as i32 + dy);
                    if u >= 0 && v >= 0 && (u as u32) < side && (v as u32) < side {
                        img.put_pixel(u as u32, v as u32, Rgb([20, 20, 140]));
                    }
                }
            }
        }
    }
    Ok(img)
}
