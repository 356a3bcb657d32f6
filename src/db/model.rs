//! The database's rows made from extracted walks: each walk's Coons model
//! and speed curves (`models`), and the tables over all walks
//! (`subjects`, `speed_profile`).

use std::collections::{BTreeMap, HashMap};

use crate::curve::{CoonsFit, chebyshev, close_cycle, fit_coons};
use crate::profile::{self, CycleProfile, MeanProfile, ProfileError};
use crate::tables::{Frame, ReadError, Table, Values};

/// The degree of each per-segment speed polynomial: a segment is a
/// quarter of the cycle, with a simpler speed curve than the whole.
pub const SEGMENT_DEGREE: usize = 8;

/// The shortest segment, as a share of the cycle, whose speed curve
/// enters the per-segment profiles: a segment of one or two samples
/// (where P4 falls next to P1) has no speed curve worth averaging.
pub const MIN_SEGMENT_SPAN: f64 = 0.03;

/// The walk id of a cycle: trial id, '-', side, cycle index.
pub fn walk_id(trial: &str, side: &str, cycle: i64) -> String {
    format!("{trial}-{side}{cycle}")
}

/// One walk's model.
#[derive(Clone, Debug)]
pub struct WalkModel {
    /// Walk id.
    pub walk: String,
    /// Trial id.
    pub trial: String,
    /// "L" or "R".
    pub side: String,
    /// Cycle index.
    pub cycle: i64,
    /// The characteristic point (0 for P1) at each position of the loop.
    pub order: [usize; 4],
    /// The fit (its loop in `order`).
    pub fit: CoonsFit,
    /// The drift removed to close the cycle, mm.
    pub closure_gap_mm: f64,
    /// The closed cycle's path length, mm.
    pub path_length_mm: f64,
    /// Its speed curves (segments in `order`).
    pub profile: CycleProfile,
}

/// The order in which the ankle meets the characteristic points whose
/// samples are `idx` (P1..P4) along a cycle of `n` samples, from P1: the
/// point at each position of the loop (0 for P1). The paper's order is
/// [0, 1, 2, 3]; crouched slow walks reach their highest point before
/// their rearmost one, [0, 3, 1, 2]. None when two points coincide.
pub fn loop_order(idx: [usize; 4], n: usize) -> Option<[usize; 4]> {
    let mut order = [0, 1, 2, 3];
    order[1..].sort_by_key(|&k| (idx[k] + n - idx[0]) % n);
    let distinct = (0..4).all(|a| (a + 1..4).all(|b| idx[a] != idx[b]));
    distinct.then_some(order)
}

pub use crate::tables::rows::{order_name, parse_order};

/// The loop of row `i` of a `models` table, in its loop order.
pub fn loop_of(models: &Frame, i: usize) -> Result<crate::curve::HermiteLoop, ReadError> {
    let rows = crate::tables::rows::ModelRow::decode(models)?;
    rows.get(i)
        .ok_or_else(|| ReadError {
            source_name: "table models".into(),
            message: format!("no row {i} ({} rows)", rows.len()),
        })?
        .hermite_loop()
}

/// The samples (in F, mm, in time order) of every walk of `poulaines`,
/// by walk id.
pub fn samples_by_walk(poulaines: &Frame) -> Result<HashMap<String, Vec<[f64; 3]>>, ReadError> {
    let trial = poulaines.str("trial")?;
    let side = poulaines.str("side")?;
    let cycle = poulaines.i64s("cycle")?;
    let sample = poulaines.i64s("sample")?;
    let (x, y, z) = (
        poulaines.f64s("x_mm")?,
        poulaines.f64s("y_mm")?,
        poulaines.f64s("z_mm")?,
    );
    let mut by: HashMap<String, Vec<(i64, [f64; 3])>> = HashMap::new();
    for i in 0..trial.len() {
        by.entry(walk_id(&trial[i], &side[i], cycle[i]))
            .or_default()
            .push((sample[i], [x[i], y[i], z[i]]));
    }
    Ok(by
        .into_iter()
        .map(|(k, mut v)| {
            v.sort_by_key(|(s, _)| *s);
            (k, v.into_iter().map(|(_, p)| p).collect())
        })
        .collect())
}

/// Models the walk `walk` from its `samples` and the frames of its
/// cycle (first frame, P1..P4 frames), sampled at `rate` Hz.
pub fn model_walk(
    walk: (&str, &str, &str, i64),
    samples: &[[f64; 3]],
    first_frame: i64,
    point_frames: [i64; 4],
    rate: f64,
) -> Result<WalkModel, String> {
    let n = samples.len() as i64;
    let mut named = [0usize; 4];
    for (k, &f) in point_frames.iter().enumerate() {
        let i = f - first_frame;
        if !(0..n).contains(&i) {
            return Err(format!(
                "P{} at frame {f} is outside its cycle (frames {first_frame}-{})",
                k + 1,
                first_frame + n - 1
            ));
        }
        named[k] = i as usize;
    }
    // Where the ankle is highest at its rearmost point (P1 and P4 on one
    // sample), P4 is taken one sample earlier: its x is then within a
    // hair of the minimum (x turns there), and the loop keeps four
    // segments, in the paper's order.
    if named[3] == named[0] {
        named[3] = (named[0] + samples.len() - 1) % samples.len();
    }
    let order =
        loop_order(named, samples.len()).ok_or("two characteristic points fall on one sample")?;
    let idx = order.map(|k| named[k]);
    let closed = close_cycle(samples);
    let fit = fit_coons(&closed.samples, idx).map_err(|e| e.to_string())?;
    let profile = profile::cycle_profile(&closed.samples, rate, idx)
        .ok_or("its speed profile is undefined (the ankle does not move)")?;
    let m = closed.samples.len();
    let path_length_mm = (0..m)
        .map(|i| {
            let (a, b) = (&closed.samples[i], &closed.samples[(i + 1) % m]);
            (0..3).map(|k| (b[k] - a[k]).powi(2)).sum::<f64>().sqrt()
        })
        .sum();
    Ok(WalkModel {
        walk: walk.0.to_string(),
        trial: walk.1.to_string(),
        side: walk.2.to_string(),
        cycle: walk.3,
        order,
        fit,
        closure_gap_mm: closed.gap_mm,
        path_length_mm,
        profile,
    })
}

/// The `models` table of `models`.
pub fn models_table(models: &[WalkModel]) -> Table {
    let f = |g: &dyn Fn(&WalkModel) -> f64| Values::F64(models.iter().map(g).collect());
    let s = |g: &dyn Fn(&WalkModel) -> String| Values::Str(models.iter().map(g).collect());
    let mut cols: Vec<(&'static str, Values)> = vec![
        ("walk", s(&|m| m.walk.clone())),
        ("trial", s(&|m| m.trial.clone())),
        ("side", s(&|m| m.side.clone())),
        (
            "cycle",
            Values::I64(models.iter().map(|m| m.cycle).collect()),
        ),
        ("loop_order", s(&|m| order_name(&m.order))),
    ];
    // Columns by characteristic point: its position in each walk's loop.
    let at = |m: &WalkModel, k: usize| m.order.iter().position(|&o| o == k).unwrap_or(k);
    const P: [[&str; 3]; 4] = [
        ["p1_x_mm", "p1_y_mm", "p1_z_mm"],
        ["p2_x_mm", "p2_y_mm", "p2_z_mm"],
        ["p3_x_mm", "p3_y_mm", "p3_z_mm"],
        ["p4_x_mm", "p4_y_mm", "p4_z_mm"],
    ];
    const T: [[&str; 3]; 4] = [
        ["t1_x_mm", "t1_y_mm", "t1_z_mm"],
        ["t2_x_mm", "t2_y_mm", "t2_z_mm"],
        ["t3_x_mm", "t3_y_mm", "t3_z_mm"],
        ["t4_x_mm", "t4_y_mm", "t4_z_mm"],
    ];
    for (k, names) in P.iter().enumerate() {
        for (a, name) in names.iter().enumerate() {
            cols.push((name, f(&|m| m.fit.model.points[at(m, k)][a])));
        }
    }
    for (k, names) in T.iter().enumerate() {
        for (a, name) in names.iter().enumerate() {
            cols.push((name, f(&|m| m.fit.model.tangents[at(m, k)][a])));
        }
    }
    for (k, name) in ["span1", "span2", "span3", "span4"].iter().enumerate() {
        cols.push((name, f(&|m| m.fit.model.spans[at(m, k)])));
    }
    let fractions = [
        "length_fraction1",
        "length_fraction2",
        "length_fraction3",
        "length_fraction4",
    ];
    for (k, name) in fractions.iter().enumerate() {
        cols.push((name, f(&|m| m.profile.length_fractions[at(m, k)])));
    }
    cols.extend([
        ("fit_rms_mm", f(&|m| m.fit.rms_mm)),
        ("fit_max_mm", f(&|m| m.fit.max_mm)),
        ("fit_excursion_mm", f(&|m| m.fit.excursion_mm)),
        (
            "fit_iterations",
            Values::I64(models.iter().map(|m| m.fit.iterations as i64).collect()),
        ),
        ("closure_gap_mm", f(&|m| m.closure_gap_mm)),
        ("path_length_mm", f(&|m| m.path_length_mm)),
        (
            "v_star",
            Values::ListF64(models.iter().map(|m| m.profile.v_star.clone()).collect()),
        ),
    ]);
    let seg = [
        "v_star_segment1",
        "v_star_segment2",
        "v_star_segment3",
        "v_star_segment4",
    ];
    for (k, name) in seg.iter().enumerate() {
        cols.push((
            name,
            Values::ListF64(
                models
                    .iter()
                    .map(|m| m.profile.segments[at(m, k)].clone())
                    .collect(),
            ),
        ));
    }
    Table {
        name: "models",
        columns: cols,
    }
}

/// A walk's speed curves, with its id and whether its loop is in the
/// paper's order (its segments then match the per-segment profiles').
#[derive(Clone, Debug)]
pub struct WalkProfile {
    /// Walk id.
    pub walk: String,
    /// Loop in the order P1 P2 P3 P4.
    pub paper_order: bool,
    /// Its curves (segments by the point they start from).
    pub profile: CycleProfile,
}

impl WalkModel {
    /// This walk's [`WalkProfile`], its segments by starting point.
    pub fn walk_profile(&self) -> WalkProfile {
        let at = |k: usize| self.order.iter().position(|&o| o == k).unwrap_or(k);
        let p = &self.profile;
        WalkProfile {
            walk: self.walk.clone(),
            paper_order: self.order == [0, 1, 2, 3],
            profile: CycleProfile {
                v_star: p.v_star.clone(),
                segments: std::array::from_fn(|k| p.segments[at(k)].clone()),
                time_fractions: std::array::from_fn(|k| p.time_fractions[at(k)]),
                length_fractions: std::array::from_fn(|k| p.length_fractions[at(k)]),
            },
        }
    }
}

/// The speed curves of every row of a `models` table.
pub fn profiles_of(models: &Frame) -> Result<Vec<WalkProfile>, ReadError> {
    let walks = models.str("walk")?.to_vec();
    let order = models.str("loop_order")?;
    let v = models.lists("v_star")?;
    let segs = [
        models.lists("v_star_segment1")?,
        models.lists("v_star_segment2")?,
        models.lists("v_star_segment3")?,
        models.lists("v_star_segment4")?,
    ];
    let spans = [
        models.f64s("span1")?,
        models.f64s("span2")?,
        models.f64s("span3")?,
        models.f64s("span4")?,
    ];
    let fr = [
        models.f64s("length_fraction1")?,
        models.f64s("length_fraction2")?,
        models.f64s("length_fraction3")?,
        models.f64s("length_fraction4")?,
    ];
    Ok((0..walks.len())
        .map(|i| WalkProfile {
            walk: walks[i].clone(),
            paper_order: order[i] == "P1 P2 P3 P4",
            profile: CycleProfile {
                v_star: v[i].clone(),
                segments: std::array::from_fn(|k| segs[k][i].clone()),
                time_fractions: std::array::from_fn(|k| spans[k][i]),
                length_fractions: std::array::from_fn(|k| fr[k][i]),
            },
        })
        .collect())
}

/// The `speed_profile` table over `walks`: the whole-cycle profile over
/// every walk; the per-segment ones, and the four put together, over the
/// walks whose loop is in the paper's order (the others' segments join
/// other points) and whose segments all span [`MIN_SEGMENT_SPAN`]. Empty without walks; a walk whose curves are not on the
/// grid is left out.
pub fn speed_profile_table(walks: &[WalkProfile]) -> Table {
    let on_grid = |w: &&WalkProfile| {
        w.profile.v_star.len() == profile::GRID
            && w.profile.segments.iter().all(|s| s.len() == profile::GRID)
    };
    let all: Vec<&WalkProfile> = walks.iter().filter(on_grid).collect();
    let paper: Vec<&WalkProfile> = all
        .iter()
        .copied()
        .filter(|w| {
            w.paper_order
                && w.profile
                    .time_fractions
                    .iter()
                    .all(|&f| f >= MIN_SEGMENT_SPAN)
        })
        .collect();
    let names = |v: &[&WalkProfile]| v.iter().map(|w| w.walk.clone()).collect::<Vec<_>>();
    let g = profile::grid();
    let mut c = Columns::default();
    let curves: Vec<&[f64]> = all.iter().map(|w| w.profile.v_star.as_slice()).collect();
    if let Some(m) = profile::mean_profile(&curves, profile::DEGREE) {
        c.push(
            "cycle",
            m.degree,
            1.0,
            m.coefficients.clone(),
            &g,
            &m,
            &m.polynomial,
            &names(&all),
            &m.errors,
        );
    }
    let refs: Vec<&CycleProfile> = paper.iter().map(|w| &w.profile).collect();
    if let Some(p) = profile::speed_profiles(&refs, SEGMENT_DEGREE) {
        let seg_names = names(&paper);
        for (k, m) in p.segments.iter().enumerate() {
            c.push(
                &format!("segment{}", k + 1),
                m.degree,
                p.time_fractions[k],
                m.coefficients.clone(),
                &g,
                m,
                &m.polynomial,
                &seg_names,
                &m.errors,
            );
        }
        // The four segment polynomials put together over the cycle, with
        // the mean spans and the walks' mean length fractions.
        let n = refs.len().max(1) as f64;
        let lf: [f64; 4] =
            std::array::from_fn(|k| refs.iter().map(|r| r.length_fractions[k]).sum::<f64>() / n);
        let coeffs: [Vec<f64>; 4] = std::array::from_fn(|k| p.segments[k].coefficients.clone());
        let poly = profile::from_segments(&coeffs, &p.time_fractions, &lf);
        c.push(
            "segments",
            SEGMENT_DEGREE,
            1.0,
            Vec::new(),
            &g,
            &p.cycle,
            &poly,
            &seg_names,
            &p.composite_errors,
        );
    }
    c.table()
}

#[derive(Default)]
struct Columns {
    profile: Vec<String>,
    degree: Vec<i64>,
    span: Vec<f64>,
    coefficients: Vec<Vec<f64>>,
    grid: Vec<Vec<f64>>,
    mean: Vec<Vec<f64>>,
    sd: Vec<Vec<f64>>,
    polynomial: Vec<Vec<f64>>,
    walks: Vec<Vec<String>>,
    rms: Vec<Vec<f64>>,
    max: Vec<Vec<f64>>,
    mean_rms: Vec<f64>,
    worst_rms: Vec<f64>,
}

impl Columns {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        name: &str,
        degree: usize,
        span: f64,
        coefficients: Vec<f64>,
        grid: &[f64],
        mean: &MeanProfile,
        polynomial: &[f64],
        walks: &[String],
        errors: &[ProfileError],
    ) {
        self.profile.push(name.to_string());
        self.degree.push(degree as i64);
        self.span.push(span);
        self.coefficients.push(coefficients);
        self.grid.push(grid.to_vec());
        self.mean.push(mean.mean.clone());
        self.sd.push(mean.sd.clone());
        self.polynomial.push(polynomial.to_vec());
        self.walks.push(walks.to_vec());
        let rms: Vec<f64> = errors.iter().map(|e| e.rms).collect();
        self.mean_rms
            .push(rms.iter().sum::<f64>() / rms.len().max(1) as f64);
        self.worst_rms.push(rms.iter().copied().fold(0.0, f64::max));
        self.rms.push(rms);
        self.max.push(errors.iter().map(|e| e.max).collect());
    }

    fn table(self) -> Table {
        let n = self.profile.len();
        Table {
            name: "speed_profile",
            columns: vec![
                ("profile", Values::Str(self.profile)),
                ("basis", Values::Str(vec![chebyshev::BASIS.to_string(); n])),
                ("degree", Values::I64(self.degree)),
                ("span", Values::F64(self.span)),
                ("coefficients", Values::ListF64(self.coefficients)),
                ("grid_t", Values::ListF64(self.grid)),
                ("mean", Values::ListF64(self.mean)),
                ("sd", Values::ListF64(self.sd)),
                ("polynomial", Values::ListF64(self.polynomial)),
                ("walks", Values::ListStr(self.walks)),
                ("rms_rel", Values::ListF64(self.rms)),
                ("max_rel", Values::ListF64(self.max)),
                ("mean_rms_rel", Values::F64(self.mean_rms)),
                ("worst_rms_rel", Values::F64(self.worst_rms)),
            ],
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The `subjects` table from all `trials` and `walks` of a version, the
/// subject of each trial id given by `subject_of`.
pub fn subjects_table(
    trials: &Frame,
    walks: &Frame,
    subject_of: &HashMap<String, String>,
) -> Result<Table, ReadError> {
    #[derive(Default)]
    struct Acc {
        trials: i64,
        walks: i64,
        height: Vec<f64>,
        mass: Vec<f64>,
        leg: Vec<f64>,
        cols: [Vec<f64>; 6],
    }
    let mut by: BTreeMap<String, Acc> = BTreeMap::new();
    let key = |trial: &str| {
        subject_of
            .get(trial)
            .cloned()
            .unwrap_or_else(|| format!("unnamed-{trial}"))
    };
    let ids = trials.str("trial")?;
    let height = trials.f64s("height_mm")?;
    let mass = trials.f64s("bodymass_kg")?;
    let (ll, rl) = (
        trials.f64s("leg_length_l_mm")?,
        trials.f64s("leg_length_r_mm")?,
    );
    for i in 0..ids.len() {
        let a = by.entry(key(&ids[i])).or_default();
        a.trials += 1;
        a.height.push(height[i]);
        a.mass.push(mass[i]);
        a.leg.push((ll[i] + rl[i]) / 2.0);
    }
    let wt = walks.str("trial")?;
    let names = [
        "femur_mm",
        "tibia_mm",
        "step_length_mm",
        "step_width_mm",
        "posture_mm",
        "speed_m_s",
    ];
    let mut cols = Vec::new();
    for n in names {
        cols.push(walks.f64s(n)?);
    }
    for i in 0..wt.len() {
        let a = by.entry(key(&wt[i])).or_default();
        a.walks += 1;
        for (k, c) in cols.iter().enumerate() {
            a.cols[k].push(c[i]);
        }
    }
    let opt = |x: f64| x.is_finite().then_some(x);
    let mut subject = Vec::new();
    let (mut nt, mut nw) = (Vec::new(), Vec::new());
    let (mut h, mut m, mut l) = (Vec::new(), Vec::new(), Vec::new());
    let mut meds: [Vec<f64>; 6] = Default::default();
    for (s, a) in by {
        subject.push(s);
        nt.push(a.trials);
        nw.push(a.walks);
        h.push(opt(median(a.height)));
        m.push(opt(median(a.mass)));
        l.push(opt(median(a.leg)));
        for (k, c) in a.cols.into_iter().enumerate() {
            meds[k].push(median(c));
        }
    }
    let [femur, tibia, step, width, posture, speed] = meds;
    Ok(Table {
        name: "subjects",
        columns: vec![
            ("subject", Values::Str(subject)),
            ("trials", Values::I64(nt)),
            ("walks", Values::I64(nw)),
            ("height_mm", Values::OptF64(h)),
            ("bodymass_kg", Values::OptF64(m)),
            ("leg_length_mm", Values::OptF64(l)),
            ("femur_mm", Values::F64(femur)),
            ("tibia_mm", Values::F64(tibia)),
            (
                "step_length_mm",
                Values::OptF64(step.into_iter().map(opt).collect()),
            ),
            ("step_width_mm", Values::F64(width)),
            ("posture_mm", Values::F64(posture)),
            ("speed_m_s", Values::F64(speed)),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loop_orders() {
        // From a foot strike: P2 near the end, P3, P4, P1.
        assert_eq!(loop_order([75, 110, 27, 65], 114), Some([0, 1, 2, 3]));
        // A crouched walk: the ankle highest (P1) before its rearmost (P4).
        assert_eq!(loop_order([86, 133, 27, 90], 135), Some([0, 3, 1, 2]));
        assert_eq!(loop_order([5, 5, 27, 90], 135), None);
        for o in [[0, 1, 2, 3], [0, 3, 1, 2]] {
            assert_eq!(parse_order(&order_name(&o)), Some(o));
        }
        assert_eq!(order_name(&[0, 3, 1, 2]), "P1 P4 P2 P3");
        assert_eq!(parse_order("P2 P1 P3 P4"), None);
        assert_eq!(parse_order("P1 P1 P3 P4"), None);
        assert_eq!(parse_order("P1 P2 P3"), None);
    }
}
