//! Shared helpers of the task-planner tests: office problems with random coordinates and
//! their brute-force optima.
#![allow(dead_code)]

use std::path::PathBuf;

/// A small deterministic generator (SplitMix64), enough for test coordinates.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// An office instance: region names (`s`, `c1`..`c9`, `l`), coordinates, requested cubicles.
pub struct Office {
    pub names: Vec<String>,
    pub coords: Vec<(f64, f64)>,
    pub requested: Vec<usize>,
}

impl Office {
    /// Nine cubicles at random in a 36 m × 25 m floor, `k` of them requested.
    pub fn random(seed: u64, k: usize) -> Office {
        let mut rng = Rng::new(seed);
        let mut names = vec!["s".to_owned()];
        names.extend((1..=9).map(|i| format!("c{i}")));
        names.push("l".to_owned());
        let coords = (0..names.len())
            .map(|_| {
                let x = (rng.unit() * 36.0 * 100.0).round() / 100.0;
                let y = (rng.unit() * 25.0 * 100.0).round() / 100.0;
                (x, y)
            })
            .collect();
        let mut cubicles: Vec<usize> = (1..=9).collect();
        for i in (1..cubicles.len()).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            cubicles.swap(i, j);
        }
        let mut requested = cubicles[..k].to_vec();
        requested.sort_unstable();
        Office {
            names,
            coords,
            requested,
        }
    }

    pub fn dist(&self, a: usize, b: usize) -> f64 {
        let (x1, y1) = self.coords[a];
        let (x2, y2) = self.coords[b];
        // Rounded to 3 decimals as written in the problem file.
        (((x1 - x2).powi(2) + (y1 - y2).powi(2)).sqrt() * 1000.0).round() / 1000.0
    }

    pub fn lift(&self) -> usize {
        self.names.len() - 1
    }

    /// The problem text; `with_dist` writes the static distance table (for the
    /// office-static domain).
    pub fn problem(&self, with_dist: bool) -> String {
        let domain = if with_dist {
            "office-static"
        } else {
            "office-attachment"
        };
        let mut s =
            format!("(define (problem office-gen)\n  (:domain {domain})\n  (:objects r - robot");
        for n in &self.names {
            s.push(' ');
            s.push_str(n);
        }
        s.push_str(" - region)\n  (:init (robot_in r s) (lift l) (= (act-cost) 0)\n");
        if !with_dist {
            s.push_str("    (= (goal-trace) 0)\n");
        }
        for c in 1..=9 {
            let get = if self.requested.contains(&c) { 1 } else { 0 };
            s.push_str(&format!("    (cubicle c{c}) (= (get c{c}) {get})\n"));
        }
        if with_dist {
            for a in 0..self.names.len() {
                for b in 0..self.names.len() {
                    s.push_str(&format!(
                        "    (= (dist {} {}) {:.3})\n",
                        self.names[a],
                        self.names[b],
                        self.dist(a, b)
                    ));
                }
            }
        }
        s.push_str("  )\n  (:goal (and (reached l)");
        for &c in &self.requested {
            s.push_str(&format!(" (collected {})", self.names[c]));
        }
        s.push_str("))\n  (:metric minimize (act-cost)))\n");
        s
    }

    /// The cheapest visiting order by brute force over permutations, with a per-trip
    /// cost `trip(distance, trips made before)`; each collection costs 4.
    pub fn brute_force(&self, trip: &dyn Fn(f64, usize) -> f64) -> f64 {
        let mut order = self.requested.clone();
        let mut best = f64::INFINITY;
        permute(&mut order, 0, &mut |perm| {
            let mut at = 0;
            let mut cost = 0.0;
            for (i, &c) in perm.iter().enumerate() {
                cost += trip(self.dist(at, c), i) + 4.0;
                at = c;
            }
            cost += trip(self.dist(at, self.lift()), perm.len());
            if cost < best {
                best = cost;
            }
        });
        best
    }
}

fn permute(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permute(v, k + 1, f);
        v.swap(k, i);
    }
}

/// Parse a domain and a problem and run the PDDL checks on both (panics on any error).
pub fn parse_checked(domain: &str, problem: &str) -> (tmpnav_pddl::Domain, tmpnav_pddl::Problem) {
    let d = tmpnav_pddl::parse_domain(domain, "domain.pddl")
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let diags = tmpnav_pddl::check_domain(&d);
    assert!(!diags.has_errors(), "{}", diags.render());
    let p = tmpnav_pddl::parse_problem(problem, "problem.pddl")
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let diags = tmpnav_pddl::check_problem(&d, &p);
    assert!(!diags.has_errors(), "{}", diags.render());
    (d, p)
}

/// The text of `rel` under `crates/pddl/tests/corpus`.
pub fn corpus(rel: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../pddl/tests/corpus")
        .join(rel);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn domain_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/domains")
        .join(name)
}

/// Validate a plan's text with the lifted validator (`tmpnav-validate`, which shares no
/// code with the grounding under test).
pub fn validate_lifted(
    domain: &tmpnav_pddl::Domain,
    problem: &tmpnav_pddl::Problem,
    plan_text: &str,
) -> Result<tmpnav_validate::Validation, tmpnav_validate::PlanError> {
    let plan =
        tmpnav_pddl::parse_plan(plan_text, "plan").unwrap_or_else(|d| panic!("{}", d.render()));
    tmpnav_validate::validate(domain, problem, &plan, "plan")
}

/// [`validate_lifted`] on the texts of a domain and a problem.
pub fn validate_texts(
    domain: &str,
    problem: &str,
    plan_text: &str,
) -> Result<tmpnav_validate::Validation, tmpnav_validate::PlanError> {
    let d = tmpnav_pddl::parse_domain(domain, "domain.pddl")
        .unwrap_or_else(|e| panic!("{}", e.render()));
    let p = tmpnav_pddl::parse_problem(problem, "problem.pddl")
        .unwrap_or_else(|e| panic!("{}", e.render()));
    validate_lifted(&d, &p, plan_text)
}

/// When `TMPNAV_DUMP_PLANS` names a directory, write the domain, problem and plan there
/// (`NAME.domain.pddl`, `NAME.problem.pddl`, `NAME.plan`) so that the plans the tests
/// produce can be checked with VAL by hand (`Validate -t 0.001 D P PLAN`).
pub fn dump(name: &str, domain: &str, problem: &str, plan: &str) {
    if let Some(dir) = std::env::var_os("TMPNAV_DUMP_PLANS") {
        let dir = PathBuf::from(dir);
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(dir.join(format!("{name}.domain.pddl")), domain);
        let _ = std::fs::write(dir.join(format!("{name}.problem.pddl")), problem);
        let _ = std::fs::write(dir.join(format!("{name}.plan")), plan);
    }
}

/// A depots-time task small enough to enumerate: one hoist at one depot, three pallets,
/// a stack of two crates to turn over and a third crate to put on top (the tests of
/// reasonable orderings and of the goal agenda).
pub const DEPOTS_SMALL: &str = "
(define (problem depots-small) (:domain Depot)
  (:objects depot0 - Depot pallet0 pallet1 pallet2 - Pallet
            crate0 crate1 crate2 - Crate hoist0 - Hoist)
  (:init (at pallet0 depot0) (at pallet1 depot0) (at pallet2 depot0)
         (at hoist0 depot0) (available hoist0) (= (power hoist0) 3)
         (at crate0 depot0) (on crate0 pallet0) (= (weight crate0) 10)
         (at crate1 depot0) (on crate1 crate0) (clear crate1) (= (weight crate1) 20)
         (at crate2 depot0) (on crate2 pallet1) (clear crate2) (= (weight crate2) 30)
         (clear pallet2))
  (:goal (and (on crate1 pallet0) (on crate0 crate1) (on crate2 crate0)))
  (:metric minimize (total-time)))";
