//! An orthographic camera that looks at the robot from its front right,
//! slightly from above, so that the sagittal plane (steps, knee bend, lean)
//! and the feet's lift off the ground are both visible.

use crate::geometry::{V3, cross, dot, normalize, sub};

/// How far the view turns from the robot's right side towards its front.
const YAW_DEGREES: f32 = 40.0;
/// How far the camera looks down.
const ELEVATION_DEGREES: f32 = 15.0;

/// Where the camera looks and how it maps the world onto the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Camera {
    target: V3,
    right: V3,
    up: V3,
    forward: V3,
    scale: f32,
    centre: (f32, f32),
}

impl Camera {
    /// A camera centred on `target`, `scale` pixels per metre, for an image
    /// of `width` x `height` pixels.
    pub(crate) fn new(target: V3, scale: f32, width: u32, height: u32) -> Self {
        let (yaw, elevation) = (YAW_DEGREES.to_radians(), ELEVATION_DEGREES.to_radians());
        // Looking along +y (from the robot's right) turned towards -x (from
        // its front), and down.
        let forward = normalize([
            -yaw.sin() * elevation.cos(),
            yaw.cos() * elevation.cos(),
            -elevation.sin(),
        ]);
        let right = normalize(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        Camera {
            target,
            right,
            up,
            forward,
            scale,
            // Left of the middle: room ahead for the robot to walk into,
            // and the label's corner close (a GIF frame spans both).
            centre: (width as f32 * 0.42, height as f32 * 0.55),
        }
    }

    /// The image position (x right, y down, in pixels) of a world point,
    /// and its depth (larger is farther).
    pub(crate) fn project(&self, point: V3) -> (f32, f32, f32) {
        let d = sub(point, self.target);
        (
            self.centre.0 + self.scale * dot(d, self.right),
            self.centre.1 - self.scale * dot(d, self.up),
            dot(d, self.forward),
        )
    }

    /// The direction the camera looks in (a face whose outward normal points
    /// the same way is turned away).
    pub(crate) fn forward(&self) -> V3 {
        self.forward
    }

    /// The point the camera is centred on.
    pub(crate) fn target(&self) -> V3 {
        self.target
    }

    /// Pixels per metre.
    pub(crate) fn scale(&self) -> f32 {
        self.scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_is_to_the_right_and_up_is_up() {
        let camera = Camera::new([0.0; 3], 100.0, 200, 100);
        let (x0, y0, _) = camera.project([0.0; 3]);
        let (x1, _, _) = camera.project([1.0, 0.0, 0.0]);
        let (_, y2, _) = camera.project([0.0, 0.0, 1.0]);
        assert!(x1 > x0 + 50.0, "{x0} {x1}");
        assert!(y2 < y0 - 50.0, "{y0} {y2}");
        // The robot's left (+y) is farther away than its right.
        let (_, _, near) = camera.project([0.0, -1.0, 0.0]);
        let (_, _, far) = camera.project([0.0, 1.0, 0.0]);
        assert!(far > near);
    }
}
