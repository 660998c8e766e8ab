//! The co-optimizer's problem at a shape ([`Setup`]): built from the scenario, its
//! curves and flat profile, the exact peak usage and hard-row violation of a shape on the
//! LP grid, the least-squares fit of a start plan onto the splines, and the plan of a
//! certified shape.

use super::linearize::first7;
use super::*;

impl<'a> Setup<'a> {
    pub(super) fn new(problem: &'a Problem<'a>, opts: &'a PlanOptions) -> Result<Self> {
        let o = &opts.optimal;
        let xb = BSplineBasis::uniform(o.degree, o.coefficients)?;
        let yb = BSplineBasis::uniform(o.hoist_degree, o.hoist_coefficients)?;
        let m = o.hoist_grid_points;
        let taus: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let limits = problem.limits;
        let yfix = HOIST_FIXED_PER_END;
        Ok(Self {
            problem,
            o: opts,
            xjets: taus.iter().map(|&t| xb.jets::<8>(t)).collect(),
            yjets: taus.iter().map(|&t| yb.jets::<8>(t)).collect(),
            nxf: xb.len() - 2 * FIXED_PER_END,
            nyf: yb.len() - 2 * yfix,
            yfix,
            xb,
            yb,
            taus,
            span: problem.target - problem.start,
            y_min: match limits.get(Quantity::MinRopeLength) {
                Some(l) => problem.consts().sling_length + l + ROPE_MARGIN,
                // Without a rope limit the payload is raised no higher than HEADROOM above
                // what the obstacles require (the highest level of the spans): a rope
                // shortened towards 0 swings faster than the linearized maps describe
                // (with vh = 2 the LP would take l1 to 0.1 mm and the prescribed
                // simulation's hook swing rate to 115°/s).
                None => {
                    problem
                        .spans
                        .iter()
                        .map(|sp| sp.level)
                        .fold(problem.depth, f64::min)
                        - HEADROOM
                }
            },
            solves: 0,
            hint: Vec::new(),
            time_hint: Vec::new(),
        })
    }

    pub(super) fn xcurve(&self, sh: &Shape) -> BSplineCurve {
        BSplineCurve::new(self.xb.clone(), sh.xi.clone()).expect("coefficient count")
    }

    pub(super) fn ycurve(&self, sh: &Shape) -> BSplineCurve {
        BSplineCurve::new(self.yb.clone(), sh.y.clone()).expect("coefficient count")
    }

    /// The flat profile of a shape.
    pub(super) fn profile(&self, sh: &Shape) -> FlatProfile {
        let x = BSplineCurve::new(
            self.xb.clone(),
            sh.xi.iter().map(|v| v * self.span).collect(),
        )
        .expect("coefficient count");
        FlatProfile {
            x2: X2Profile::Spline {
                start: self.problem.start,
                curve: x,
            },
            y2: HoistProfile::spline(self.problem.depth, self.ycurve(sh))
                .expect("degree ≥ 9 (FIELDS)"),
        }
    }

    /// Taylor coefficients 0…6 of a curve at grid point i from the basis jets.
    pub(super) fn taylor(jets: &BasisJets<8>, coeffs: &[f64]) -> [f64; 8] {
        let mut out = [0.0; 8];
        for r in 0..jets.len {
            let c = coeffs[jets.first + r];
            for (o, v) in out.iter_mut().zip(jets.jets[r].0) {
                *o += c * v;
            }
        }
        out
    }

    /// What the rows of the LP grid need at T ([`AtT`]): formed once per linearization or
    /// usage evaluation.
    pub(super) fn at(&self, t: f64) -> AtT {
        let consts = self.problem.consts();
        AtT {
            big_g: consts.gravity * t * t,
            lim: tau_limits(&self.problem.limits, t),
            hoist: self.hoist_rows(t),
            jerk: self.jerk_limit(t),
            c: consts.hook_ratio,
            l2: consts.sling_length,
        }
    }

    /// The hoist limits in τ units at T: (Taylor order k, factor k!, limit · Tᵏ).
    pub(super) fn hoist_rows(&self, t: f64) -> Vec<(usize, f64, f64)> {
        Quantity::time_bounding_hoist()
            .filter_map(|q| {
                let k = q.spec().time_power;
                // k! of the τ-derivative row of y2 (exact for k ≤ 3).
                let factorial = (1..=k).product::<i32>() as f64;
                self.problem
                    .limits
                    .get(q)
                    .map(|l| (k as usize, factorial, l * t.powi(k)))
            })
            .collect()
    }

    /// The trolley jerk limit in τ units at T (limit · T³), if set.
    pub(super) fn jerk_limit(&self, t: f64) -> Option<f64> {
        let q = Quantity::TrolleyJerk;
        self.problem
            .limits
            .get(q)
            .map(|l| l * t.powi(q.spec().time_power))
    }

    /// (τ, span index) of every edge crossing of ξ (entry and exit), solved exactly.
    pub(super) fn crossings(&self, x: &BSplineCurve) -> Vec<(f64, f64, f64)> {
        // (τ_entry, τ_exit, level)
        self.problem
            .spans
            .iter()
            .map(|sp| {
                let e = x.crossing((sp.entry - self.problem.start) / self.span);
                let q = x.crossing((sp.exit - self.problem.start) / self.span);
                (e, q, sp.level)
            })
            .collect()
    }

    /// Taylor coefficients 0…7 of ξ and Y at every LP point: all that the usage of a
    /// shape at any T needs.
    pub(super) fn taylors(&self, sh: &Shape) -> Vec<([f64; 8], [f64; 8])> {
        self.xjets
            .iter()
            .zip(&self.yjets)
            .map(|(xj, yj)| (Self::taylor(xj, &sh.xi), Self::taylor(yj, &sh.y)))
            .collect()
    }

    /// Peak usage at T on the LP grid (exact) of a shape given by its [`Setup::taylors`];
    /// +∞ where the maps are singular.
    pub(super) fn usage_at(&self, tay: &[([f64; 8], [f64; 8])], t: f64) -> f64 {
        let AtT {
            big_g,
            lim,
            hoist,
            jerk,
            c,
            l2,
        } = self.at(t);
        let mut usage = 0.0f64;
        for (xt, yt) in tay {
            let x: [f64; 8] = std::array::from_fn(|k| xt[k] * self.span);
            let (x7, y7) = (first7(&x), Jet(first7(yt)));
            let q = signed_quantities(&x7, &y7, big_g, c, l2);
            for (v, qq) in q.iter().zip(LP_QUANTITIES) {
                usage = usage.max(v.abs() / lim[qq]);
            }
            if let Some(l) = jerk {
                let (v, _, _, _) = jerk_derivatives(&x, &Jet(*yt), big_g, c, l2);
                usage = usage.max(v.abs() / l);
            }
            for &(k, f, l) in &hoist {
                usage = usage.max((f * yt[k]).abs() / l);
            }
            usage = usage.max(4.0 * yt[2] / big_g);
        }
        if usage.is_finite() {
            usage
        } else {
            f64::INFINITY
        }
    }

    /// Largest hard-row violation of a shape on the LP grid (exact; T-independent).
    pub(super) fn violation(&self, sh: &Shape, tay: &[([f64; 8], [f64; 8])]) -> f64 {
        let mut viol = 0.0f64;
        for (xt, yt) in tay {
            viol = viol.max(-xt[1]).max(self.y_min - yt[0]);
        }
        for v in &sh.y {
            viol = viol.max(v - self.problem.depth);
        }
        for v in &sh.xi {
            viol = viol.max(v - 1.0).max(-v);
        }
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            viol = viol.max(yc.value(te) - target).max(yc.value(tx) - target);
            for &tau in self.taus.iter().filter(|&&tau| tau > te && tau < tx) {
                viol = viol.max(yc.value(tau) - (level - INTERIOR_MARGIN));
            }
        }
        viol.max(0.0)
    }

    /// Peak usage and largest hard-row violation of a shape at T on the LP grid (exact).
    pub(super) fn eval(&self, sh: &Shape, t: f64) -> Eval {
        let tay = self.taylors(sh);
        Eval {
            usage: self.usage_at(&tay, t),
            violation: self.violation(sh, &tay),
        }
    }

    /// A least-squares fit of the splines to a profile's flat outputs, ends fixed.
    pub(super) fn fit(&self, p: &FlatProfile) -> Shape {
        let xi = match &p.x2 {
            X2Profile::Spline { curve, .. } if curve.basis() == &self.xb => {
                curve.coefficients().iter().map(|c| c / self.span).collect()
            }
            x2 => fit_curve(&self.xb, FIXED_PER_END, 0.0, 1.0, |tau| {
                (x2.jet::<1>(tau).0[0] - self.problem.start) / self.span
            }),
        };
        let y = fit_curve(
            &self.yb,
            self.yfix,
            self.problem.depth,
            self.problem.depth,
            |tau| p.y2.jet::<1>(tau).0[0],
        );
        Shape { xi, y }
    }

    /// The plan of a certified shape at T.
    pub(super) fn plan(&self, sh: &Shape, t: f64, grid: &Grid, checks: usize) -> Plan {
        let check = grid.check(t);
        let profile = self.profile(sh);
        let crossings = self.problem.crossings_of(&profile.x2, t);
        Plan {
            method: Method::Optimal,
            transport_time: t,
            obstacle_time: crossings.first().map(|c| c.entry_time),
            crossings,
            usage: check.usage,
            active_constraint: check.usage.active(),
            feasibility_checks: checks,
            solves: checks,
            // Set by the caller, which knows the start (`plan.rs`).
            start_method: None,
            infeasible_below: 0.0,
            bracket_contains_optimum: false,
            profile,
            params: self.problem.params,
            robust: None,
        }
    }
}

/// Least-squares fit of f on `basis` at 40 points per coefficient, the first and last
/// `fixed` coefficients fixed at `a` and `b`.
pub(super) fn fit_curve(
    basis: &BSplineBasis,
    fixed: usize,
    a: f64,
    b: f64,
    f: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let n = basis.len();
    let nf = n - 2 * fixed;
    let m = 40 * n;
    let mut am = DMatrix::<f64>::zeros(m, nf);
    let mut rhs = DVector::<f64>::zeros(m);
    for i in 0..m {
        let tau = i as f64 / (m - 1) as f64;
        let jets = basis.jets::<1>(tau);
        let mut r = f(tau);
        for k in 0..jets.len {
            let j = jets.first + k;
            let v = jets.jets[k].0[0];
            if j < fixed {
                r -= a * v;
            } else if j >= n - fixed {
                r -= b * v;
            } else {
                am[(i, j - fixed)] = v;
            }
        }
        rhs[i] = r;
    }
    let sol = am
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(nf));
    let mut out = vec![a; n];
    for j in 0..nf {
        out[fixed + j] = sol[j];
    }
    for v in out.iter_mut().skip(n - fixed) {
        *v = b;
    }
    out
}
