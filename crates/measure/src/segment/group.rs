//! Grouping sequences of about the same speed (the paper's 25 sequences at 117 km/h).
//!
//! The speeds are sorted; the densest run of them spanning at most `width_kmh` becomes a
//! group (ties: the tighter span, then the lower speed), its members are taken out, and the
//! search repeats on what is left on either side, never across a group already made, so groups
//! do not interleave. Deterministic; dense clusters are found first and are not split by a
//! neighbour that happens to be a little slower.

/// Groups of indices into `speeds_kmh` whose speeds all lie within `width_kmh` of each other;
/// groups in increasing speed, members in increasing index. Non-finite speeds are left out.
pub fn group(speeds_kmh: &[f64], width_kmh: f64) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..speeds_kmh.len())
        .filter(|&i| speeds_kmh[i].is_finite())
        .collect();
    order.sort_by(|&a, &b| speeds_kmh[a].total_cmp(&speeds_kmh[b]).then(a.cmp(&b)));
    let v = |k: usize| speeds_kmh[order[k]];
    let width = if width_kmh.is_finite() {
        width_kmh.max(0.0)
    } else {
        0.0
    };
    // Runs of `order` not yet grouped, as [start, end).
    let mut free: Vec<(usize, usize)> = vec![(0, order.len())];
    let mut groups: Vec<(usize, usize)> = Vec::new();
    loop {
        // Best window: (count, -span, -start speed) maximal.
        let mut best: Option<(usize, usize, f64)> = None; // (start, end, span)
        for &(a, b) in &free {
            let mut hi = a;
            for lo in a..b {
                hi = hi.max(lo);
                while hi < b && v(hi) - v(lo) <= width + 1e-9 {
                    hi += 1;
                }
                let (count, span) = (hi - lo, v(hi - 1) - v(lo));
                let better = match best {
                    None => true,
                    Some((s, e, sp)) => count > e - s || (count == e - s && span < sp - 1e-12),
                };
                if better {
                    best = Some((lo, hi, span));
                }
            }
        }
        let Some((s, e, _)) = best else { break };
        groups.push((s, e));
        let k = free
            .iter()
            .position(|&(a, b)| a <= s && e <= b)
            .expect("the window lies in one free run");
        let (a, b) = free.remove(k);
        if e < b {
            free.insert(k, (e, b));
        }
        if a < s {
            free.insert(k, (a, s));
        }
    }
    groups.sort_by_key(|g| g.0);
    groups
        .into_iter()
        .map(|(s, e)| {
            let mut m: Vec<usize> = order[s..e].to_vec();
            m.sort_unstable();
            m
        })
        .collect()
}

/// The name a group goes by in reports and listings: its mean speed rounded to the km/h
/// ("117 km/h"), or to 0.1 km/h when an earlier group in `taken` has that name already.
pub fn label(speed_kmh: f64, taken: &[String]) -> String {
    let l = format!("{speed_kmh:.0} km/h");
    if taken.contains(&l) {
        format!("{speed_kmh:.1} km/h")
    } else {
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_like_clusters() {
        // 25 around 117 km/h, 20 around 137, and a few strays.
        let mut v: Vec<f64> = (0..25).map(|k| 116.2 + 0.07 * k as f64).collect();
        v.extend((0..20).map(|k| 136.3 + 0.08 * k as f64));
        v.extend([60.0, 112.9, 142.0]);
        let g = group(&v, 4.0);
        let sizes: Vec<usize> = g.iter().map(|m| m.len()).collect();
        assert_eq!(sizes, vec![1, 1, 25, 20, 1]);
        assert_eq!(g[2], (0..25).collect::<Vec<_>>());
        assert_eq!(g[3], (25..45).collect::<Vec<_>>());
    }

    #[test]
    fn a_dense_cluster_is_not_split_by_a_slower_neighbour() {
        // Greedy from the lowest speed would take 113..117 and split the 117-118 cluster.
        let v = [113.0, 115.5, 117.0, 117.2, 117.5, 117.8, 118.0];
        let g = group(&v, 4.0);
        assert_eq!(g, vec![vec![0], vec![1, 2, 3, 4, 5, 6]]);
    }

    #[test]
    fn empty_and_nan() {
        assert!(group(&[], 4.0).is_empty());
        assert_eq!(group(&[f64::NAN, 100.0], 4.0), vec![vec![1]]);
    }
}
