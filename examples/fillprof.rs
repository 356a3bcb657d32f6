use poulaine::fill::gaps::Gap;
use poulaine::fill::markers::Markers;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = &args[1];
    let len_s: f64 = args[2].parse().unwrap();
    let count: usize = args[3].parse().unwrap();
    let reps: usize = args[4].parse().unwrap();
    let c = poulaine::c3d::read_file(std::path::Path::new(path)).unwrap();
    let t = poulaine::fill::markers::trajectories(&c);
    let m0 = t.markers();
    let keep: Vec<usize> = (0..m0.count)
        .filter(|&k| m0.valid_over(k, 0..m0.frames))
        .collect();
    let t = t.select(&keep);
    let m = t.markers();
    let segment = poulaine::fill::evaluate::rigid_groups(&m);
    let len = (len_s * m.rate).round() as usize;
    let mut rng = poulaine::rng::Rng::new(1);
    let mut total = 0.0;
    let mut n = 0;
    let mut done = 0;
    while done < reps {
        let start = 10 + rng.below(m.frames - 20 - len - len / 2);
        let mut gaps: Vec<Gap> = Vec::new();
        for _ in 0..100 {
            if gaps.len() == count {
                break;
            }
            let marker = rng.below(m.count);
            let seg = segment[marker].unwrap_or(usize::MAX - marker);
            if gaps.iter().any(|g| {
                g.marker == marker || segment[g.marker].unwrap_or(usize::MAX - g.marker) == seg
            }) {
                continue;
            }
            let first = start
                + if gaps.is_empty() {
                    0
                } else {
                    rng.below(len / 2 + 1)
                };
            gaps.push(Gap {
                marker,
                first,
                last: first + len - 1,
            });
        }
        if gaps.len() < count {
            continue;
        }
        let mut valid = m.valid.to_vec();
        for g in &gaps {
            for f in g.first..=g.last {
                valid[f * m.count + g.marker] = false;
            }
        }
        let hidden = Markers { valid: &valid, ..m };
        let t0 = std::time::Instant::now();
        let out = poulaine::fill::cascade::fill(
            &hidden,
            &poulaine::fill::cascade::FillOptions::default(),
        );
        total += t0.elapsed().as_secs_f64() * 1000.0;
        n += out.iter().filter(|g| g.filled.is_some()).count();
        done += 1;
    }
    println!("{:.3} ms/fill ({} gaps filled)", total / reps as f64, n);
}
