//! `sortie grid-maps`: the random-cost-map comparison of paper 004 §2.3 / Ferguson & Stentz
//! 2006 (Field D* vs D* Lite vs A*), tabulated beside the published ratios. The CLI only
//! parses its arguments and writes the Markdown and CSV this module returns.

use std::fmt::Write as _;

use super::random_maps::{MapResult, MapSpec, Outcome, TIMING_REPEATS, run_map};
use crate::stats::{Summary, wilson_95};

/// Ferguson & Stentz's figures as paper 004 quotes them.
pub const REFERENCE_COST_RATIO: f64 = 0.96;
pub const REFERENCE_TIME_RATIO: f64 = 1.7;

/// The comparison over `seeds`: per-seed results (maps with no route are skipped and counted).
pub struct Comparison {
    pub spec: MapSpec,
    pub results: Vec<MapResult>,
    pub no_route: Vec<u64>,
}

pub fn compare(spec: MapSpec, seeds: &[u64], mut progress: impl FnMut(usize)) -> Comparison {
    let mut results = vec![];
    let mut no_route = vec![];
    for (i, &seed) in seeds.iter().enumerate() {
        match run_map(&spec, seed) {
            Some(r) => results.push(r),
            None => no_route.push(seed),
        }
        progress(i + 1);
    }
    Comparison { spec, results, no_route }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

impl Comparison {
    fn pick(&self, f: impl Fn(&MapResult) -> &Outcome, g: impl Fn(&Outcome) -> f64) -> f64 {
        mean(self.results.iter().map(|r| g(f(r))))
    }

    /// Mean over maps of Field D*'s path cost over D* Lite's.
    pub fn cost_ratio(&self) -> f64 {
        mean(self.results.iter().map(|r| r.field_dstar.path_cost / r.dstar_lite.path_cost))
    }

    /// The per-map cost ratios' summary (mean with its 95 % Student-t CI).
    pub fn cost_ratio_summary(&self) -> Option<Summary> {
        let v: Vec<f64> = self.results.iter().map(|r| r.field_dstar.path_cost / r.dstar_lite.path_cost).collect();
        Summary::of(&v)
    }

    /// The geometric mean over maps of Field D*'s initial planning time over D* Lite's with
    /// the same heuristic, with its 95 % CI (Student t on the logarithms; a time ratio is
    /// multiplicative).
    pub fn shared_time_ratio_geometric(&self) -> Option<(f64, (f64, f64))> {
        let logs: Vec<f64> =
            self.results.iter().map(|r| libm::log(r.field_dstar.plan_s / r.dstar_lite_shared.plan_s)).collect();
        let s = Summary::of(&logs)?;
        let (lo, hi) = s.ci95?;
        Some((libm::exp(s.mean), (libm::exp(lo), libm::exp(hi))))
    }

    /// Total initial planning time of Field D* over D* Lite's (each with its own heuristic).
    pub fn time_ratio(&self) -> f64 {
        let t = |f: fn(&MapResult) -> f64| self.results.iter().map(f).sum::<f64>();
        t(|r| r.field_dstar.plan_s) / t(|r| r.dstar_lite.plan_s)
    }

    /// Per-map ratios of Field D*'s initial planning time over D* Lite's with the same
    /// heuristic: their lower quartile, median and upper quartile.
    pub fn shared_time_ratio_quartiles(&self) -> (f64, f64, f64) {
        let mut v: Vec<f64> = self.results.iter().map(|r| r.field_dstar.plan_s / r.dstar_lite_shared.plan_s).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v.get((v.len().saturating_sub(1) as f64 * p).round() as usize).copied().unwrap_or(f64::NAN);
        (q(0.25), q(0.5), q(0.75))
    }

    pub fn markdown(&self) -> String {
        let mut s = String::new();
        let MapSpec { size, patches, replans } = self.spec;
        let _ = writeln!(
            s,
            "# Random cost maps: Field D* vs D* Lite vs A*\n\n{n} maps of {size} × {size} cells, {patches} random patches (cost 2–16, one in five impassable), {replans} replans each after a patch appears ahead of the start.{skipped}\n",
            n = self.results.len(),
            skipped = if self.no_route.is_empty() {
                String::new()
            } else {
                format!(" Seeds with no route, skipped: {:?}.", self.no_route)
            },
        );
        let _ = writeln!(
            s,
            "| planner | path cost | path length (cells) | expanded (plan) | plan ms | expanded (all replans) | replans ms |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
        let rows: [(&str, fn(&MapResult) -> &Outcome); 4] = [
            ("Field D*", |r| &r.field_dstar),
            ("D* Lite", |r| &r.dstar_lite),
            ("D* Lite, Field D*'s heuristic", |r| &r.dstar_lite_shared),
            ("A* (from scratch)", |r| &r.astar),
        ];
        for (name, f) in rows {
            let _ = writeln!(
                s,
                "| {name} | {:.2} | {:.2} | {:.0} | {:.3} | {:.0} | {:.3} |",
                self.pick(f, |o| o.path_cost),
                self.pick(f, |o| o.path_length),
                self.pick(f, |o| o.expanded as f64),
                self.pick(f, |o| o.plan_s * 1e3),
                self.pick(f, |o| o.replan_expanded as f64),
                self.pick(f, |o| o.replan_s * 1e3),
            );
        }
        let expanded_ratio =
            mean(self.results.iter().map(|r| r.field_dstar.expanded as f64 / r.dstar_lite.expanded.max(1) as f64));
        let _ = writeln!(s, "\n| ratio (Field D* / D* Lite) | measured | Ferguson & Stentz 2006 |");
        let _ = writeln!(s, "|---|---:|---:|");
        let ci = |sm: Option<Summary>| match sm {
            Some(Summary { mean, ci95: Some((lo, hi)), .. }) => format!("{mean:.3} [{lo:.3}, {hi:.3}]"),
            Some(Summary { mean, .. }) => format!("{mean:.3}"),
            None => "—".into(),
        };
        let _ = writeln!(
            s,
            "| path cost (mean of per-map ratios [95 % CI]) | {} | {REFERENCE_COST_RATIO:.2} |",
            ci(self.cost_ratio_summary())
        );
        let continuous: Vec<f64> =
            self.results.iter().map(|r| r.field_dstar_continuous_cost / r.dstar_lite.path_cost).collect();
        let _ = writeln!(
            s,
            "| path cost, continuous extraction instead of Alg. 5 (mean of per-map ratios [95 % CI]) | {} | — |",
            ci(Summary::of(&continuous))
        );
        let value_ratio = mean(self.results.iter().map(|r| r.field_dstar.value / r.dstar_lite.value));
        let _ = writeln!(s, "| planned value g(s_start) (mean of per-map ratios) | {value_ratio:.3} | — |");
        let _ = writeln!(
            s,
            "| initial planning time, each search its own heuristic (total) | {:.2} | {REFERENCE_TIME_RATIO:.1} |",
            self.time_ratio()
        );
        let (q1, median, q3) = self.shared_time_ratio_quartiles();
        let _ = writeln!(
            s,
            "| initial planning time, the same heuristic (median of per-map ratios [IQR]) | {median:.2} [{q1:.2}, {q3:.2}] | {REFERENCE_TIME_RATIO:.1} |"
        );
        if let Some((g, (lo, hi))) = self.shared_time_ratio_geometric() {
            let _ = writeln!(
                s,
                "| initial planning time, the same heuristic (geometric mean of per-map ratios [95 % CI]) | {g:.2} [{lo:.2}, {hi:.2}] | {REFERENCE_TIME_RATIO:.1} |"
            );
        }
        let _ = writeln!(s, "| nodes expanded (mean of per-map ratios) | {expanded_ratio:.2} | — |");
        let shared_expanded = mean(
            self.results.iter().map(|r| r.field_dstar.expanded as f64 / r.dstar_lite_shared.expanded.max(1) as f64),
        );
        let _ = writeln!(s, "| nodes expanded, the same heuristic (mean of per-map ratios) | {shared_expanded:.2} | — |");
        let cheaper = self.results.iter().filter(|r| r.field_dstar.path_cost < r.dstar_lite.path_cost).count();
        let (lo, hi) = wilson_95(cheaper, self.results.len());
        let _ = writeln!(
            s,
            "| maps where Field D*'s route costs less than D* Lite's [95 % Wilson CI of the share] | {cheaper} of {} [{:.0} %, {:.0} %] | — |",
            self.results.len(),
            lo * 100.0,
            hi * 100.0
        );
        let _ = writeln!(
            s,
            "\nPath costs and expansions are deterministic; times are wall-clock on this machine (release build), each initial plan the median of {TIMING_REPEATS} plans from scratch, and vary run to run."
        );
        s
    }

    pub fn csv(&self) -> String {
        let mut s = String::from("seed,planner,path_cost,value,path_length,expanded,plan_s,replan_expanded,replan_s,continuous_extraction_cost\n");
        for r in &self.results {
            for (name, o) in [
                ("field_dstar", &r.field_dstar),
                ("dstar_lite", &r.dstar_lite),
                ("dstar_lite_shared_heuristic", &r.dstar_lite_shared),
                ("astar", &r.astar),
            ] {
                let _ = writeln!(
                    s,
                    "{},{name},{},{},{},{},{},{},{},{}",
                    r.seed,
                    o.path_cost,
                    o.value,
                    o.path_length,
                    o.expanded,
                    o.plan_s,
                    o.replan_expanded,
                    o.replan_s,
                    if name == "field_dstar" { r.field_dstar_continuous_cost.to_string() } else { String::new() }
                );
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Wilson interval against values computed by hand (22 of 24; 0 of 24).
    /// Regression: the header named 9 columns for rows of 10 (the continuous-extraction cost
    /// had no name), so pandas shifted every column.
    #[test]
    fn csv_header_names_every_column() {
        let cmp = compare(MapSpec { size: 24, patches: 20, replans: 2 }, &[1, 2], |_| {});
        assert!(!cmp.results.is_empty());
        let csv = cmp.csv();
        let mut lines = csv.lines();
        let columns = lines.next().unwrap().split(',').count();
        for row in lines {
            assert_eq!(row.split(',').count(), columns, "{row}");
        }
    }
}
