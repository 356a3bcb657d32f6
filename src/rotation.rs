//! Elementary rotations about the lab's axes, right-handed, angles in
//! radians: the synthetic walker builds its segments with them, and the
//! validation reads the walkers' truth angles back with the same
//! conventions (Cardan sequences are products of these).

use nalgebra::Matrix3;

type M3 = Matrix3<f64>;

/// Rotation about x by `a` radians.
pub fn rot_x(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` radians.
pub fn rot_y(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` radians.
pub fn rot_z(a: f64) -> M3 {
    let (s, c) = a.sin_cos();
    M3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}
