//! The lab's vertical and the poulaine frame F.
//!
//! The vertical is read from the data: the lab axis along which the pelvis
//! markers sit farthest above the ankle markers, with the sign that points
//! up (DESIGN.md: "the axis along which the pelvis varies least" alone
//! picks the wrong axis on real files). F, per cycle: origin at the
//! mid-hip point, z up, x the horizontal direction of the mid-hip point's
//! travel over the cycle, y = z × x; F translates with the pelvis and does
//! not rotate with it.

use nalgebra::Matrix3;

use super::V3;
use super::input::GaitInput;

/// A lab axis and its sign: the lab's vertical.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vertical {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    /// +1 if up is the positive direction.
    pub sign: i8,
}

impl Vertical {
    /// The unit vector pointing up.
    pub fn up(self) -> V3 {
        let mut v = V3::zeros();
        v[self.axis] = f64::from(self.sign);
        v
    }

    /// "z", "-y", ...
    pub fn name(self) -> String {
        format!(
            "{}{}",
            if self.sign < 0 { "-" } else { "" },
            ["x", "y", "z"][self.axis]
        )
    }
}

/// `--vertical z|y` on the command line: the two verticals labs use, up
/// positive (written by hand: a struct, not an enum).
impl clap::ValueEnum for Vertical {
    fn value_variants<'a>() -> &'a [Self] {
        &[Vertical { axis: 2, sign: 1 }, Vertical { axis: 1, sign: 1 }]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        match (self.axis, self.sign) {
            (2, 1) => Some(clap::builder::PossibleValue::new("z")),
            (1, 1) => Some(clap::builder::PossibleValue::new("y")),
            _ => None,
        }
    }
}

/// The vertical found from the pelvis markers' height over the ankles
/// (None without both).
pub fn find_vertical(g: &GaitInput) -> Option<Vertical> {
    let mut sum = V3::zeros();
    let mut n = 0;
    for f in 0..g.frames {
        let pelvis: Vec<V3> = ["LASI", "RASI"].iter().filter_map(|r| g.at(r, f)).collect();
        let feet: Vec<V3> = ["LANK", "RANK"].iter().filter_map(|r| g.at(r, f)).collect();
        if pelvis.is_empty() || feet.is_empty() {
            continue;
        }
        let p = pelvis.iter().sum::<V3>() / pelvis.len() as f64;
        let a = feet.iter().sum::<V3>() / feet.len() as f64;
        sum += p - a;
        n += 1;
    }
    if n == 0 {
        return None;
    }
    let axis = (0..3).max_by(|&a, &b| sum[a].abs().total_cmp(&sum[b].abs()))?;
    Some(Vertical {
        axis,
        sign: if sum[axis] >= 0.0 { 1 } else { -1 },
    })
}

/// The frame F of a cycle whose mid-hip point travels by `travel`: its
/// axes as rows, so that `f * v` gives v's coordinates in F.
pub fn poulaine_frame(travel: V3, vertical: Vertical) -> Option<Matrix3<f64>> {
    let z = vertical.up();
    let x = (travel - z * travel.dot(&z)).try_normalize(1e-6)?;
    let y = z.cross(&x);
    Some(Matrix3::from_rows(&[
        x.transpose(),
        y.transpose(),
        z.transpose(),
    ]))
}
