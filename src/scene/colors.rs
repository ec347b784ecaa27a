//! The colours of what is drawn: one per actor (its `color`, else a palette), and those of
//! the floor, the grid, the marks and the provenance of joints.

use ecolor::Color32;

use crate::project::Project;

/// A distinct colour per actor (Sasha Trubetskoy's 20 distinct colours, the first ones).
const PALETTE: [[f32; 3]; 8] = [
    [0.902, 0.098, 0.294],
    [0.235, 0.706, 0.294],
    [0.0, 0.510, 0.784],
    [0.961, 0.510, 0.188],
    [0.569, 0.118, 0.706],
    [0.275, 0.941, 0.941],
    [0.941, 0.196, 0.902],
    [0.824, 0.961, 0.235],
];

pub const FLOOR_COLOR: [f32; 4] = [1.0, 0.85, 0.1, 1.0];
pub const GRID_COLOR: [f32; 4] = [1.0, 1.0, 1.0, 0.35];
pub const CLICKED_COLOR: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
pub const OCCLUDED_COLOR: [f32; 4] = [0.6, 0.6, 0.6, 1.0];
pub const TRACKED_COLOR: [f32; 4] = [0.3, 0.95, 1.0, 1.0];
/// The centre of a joint fitted to the pose network's 2D joint (a proposal).
pub const PROPOSED_COLOR: [f32; 4] = [0.8, 0.5, 1.0, 1.0];
/// The centre of a joint fitted to another program's imported detection.
pub const DETECTED_COLOR: [f32; 4] = [0.55, 1.0, 0.45, 1.0];
pub const HIGHLIGHT_COLOR: [f32; 4] = [1.0, 1.0, 0.0, 1.0];
/// A bone whose side in depth the fit could not settle (a depth hint would).
pub const UNCERTAIN_COLOR: [f32; 4] = [1.0, 0.55, 0.0, 1.0];

/// An actor's colour: its `color` field ("#rrggbb", or the short and alpha forms egui
/// reads) or the palette's.
pub fn actor_color(project: &Project, actor_index: usize) -> [f32; 4] {
    let parsed = project
        .actors
        .get(actor_index)
        .and_then(|a| a.color.as_deref())
        .and_then(parse_hex_color);
    let [r, g, b] = parsed.unwrap_or(PALETTE[actor_index % PALETTE.len()]);
    [r, g, b, 1.0]
}

/// "#rrggbb" → RGB 0..1 (egui's parser, [`Color32::from_hex`]; the alpha is not used).
pub fn parse_hex_color(text: &str) -> Option<[f32; 3]> {
    let color = Color32::from_hex(text).ok()?;
    Some([color.r(), color.g(), color.b()].map(|v| f32::from(v) / 255.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_colours_parse_and_bad_ones_fall_back() {
        assert_eq!(parse_hex_color("#ff0000"), Some([1.0, 0.0, 0.0]));
        assert_eq!(parse_hex_color("ff0000"), None);
        assert_eq!(parse_hex_color("#ff0"), Some([1.0, 1.0, 0.0]));
        assert_eq!(parse_hex_color("#ff00f"), None);
        assert_eq!(parse_hex_color("#gg0000"), None);
        assert_eq!(parse_hex_color("#ééé"), None);
    }
}
