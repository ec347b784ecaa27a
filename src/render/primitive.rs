//! The overlay's primitives: line segments, discs and rings in image pixels, with widths in
//! viewport pixels, as the overlay shader draws them.

/// What a primitive draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A segment from `a` to `b` with round ends, `size_px` wide.
    Line,
    /// A filled disc at `a`, `size_px` across.
    Disc,
    /// A circle outline (2 px) at `a`, `size_px` across.
    Ring,
}

/// One overlay primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Primitive {
    pub a: [f32; 2],
    pub b: [f32; 2],
    /// RGBA, 0..1, not premultiplied.
    pub color: [f32; 4],
    pub size_px: f32,
    pub shape: Shape,
}

impl Primitive {
    pub fn line(a: [f32; 2], b: [f32; 2], width_px: f32, color: [f32; 4]) -> Primitive {
        Primitive {
            a,
            b,
            color,
            size_px: width_px,
            shape: Shape::Line,
        }
    }

    pub fn disc(centre: [f32; 2], diameter_px: f32, color: [f32; 4]) -> Primitive {
        Primitive {
            a: centre,
            b: centre,
            color,
            size_px: diameter_px,
            shape: Shape::Disc,
        }
    }

    pub fn ring(centre: [f32; 2], diameter_px: f32, color: [f32; 4]) -> Primitive {
        Primitive {
            a: centre,
            b: centre,
            color,
            size_px: diameter_px,
            shape: Shape::Ring,
        }
    }

    /// Whether every coordinate is finite (others are not drawn).
    pub fn is_finite(&self) -> bool {
        self.a.iter().chain(&self.b).all(|v| v.is_finite()) && self.size_px.is_finite()
    }
}

/// Floats per instance in the overlay's vertex buffer.
pub const INSTANCE_FLOATS: usize = 10;

/// The instance data of the overlay shader (`p0, p1, color, size_px, kind`).
pub fn instance_data(primitives: &[Primitive]) -> Vec<[f32; INSTANCE_FLOATS]> {
    primitives
        .iter()
        .map(|p| {
            let (a, b) = if p.is_finite() {
                (p.a, p.b)
            } else {
                // Degenerate and transparent: nothing is drawn.
                ([0.0; 2], [0.0; 2])
            };
            let alpha = if p.is_finite() { p.color[3] } else { 0.0 };
            let kind = match p.shape {
                Shape::Line => 0.0,
                Shape::Disc => 1.0,
                Shape::Ring => 2.0,
            };
            [
                a[0],
                a[1],
                b[0],
                b[1],
                p.color[0],
                p.color[1],
                p.color[2],
                alpha,
                if p.is_finite() { p.size_px } else { 0.0 },
                kind,
            ]
        })
        .collect()
}
