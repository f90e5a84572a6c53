//! Wrong formulas, injected one at a time: each must make some obligation fail,
//! while Tether's own formulas certify every obligation.

use std::path::Path;

use inari::Interval;
use tether_design::enclosure::{exp_neg, point};
use tether_design::{
    Gains, GuaranteeRadii, Prop3Enclosures, SaturationLevels, Team, Variant, VehicleClass,
};
use tether_verify::certificate::{Request, certify};
use tether_verify::class::Settings;
use tether_verify::model::{self, Model};

/// The closed form with one term changed by `which`.
fn closed_form(class: &VehicleClass, g: &Gains, which: u8) -> Prop3Enclosures {
    let p = class.params();
    let two = point(2.0);
    let (mu, delta) = (point(p.accel_bound), point(p.disturbance_bound));
    let omega = point(p.desired_speed_bound) + point(p.planner_speed);
    let (alpha, beta, lambda) = (point(g.alpha), point(g.beta), point(g.lambda));
    let c_v = if which == 4 {
        (mu - delta) / two
    } else {
        (mu + delta) / two
    };
    let v = c_v / alpha;
    let e = exp_neg(g.lambda);
    let d = point(1.0) - e;
    let k = point(1.0) - lambda * e / d;
    let first = if which == 1 { point(0.0) } else { delta };
    let last = if which == 2 {
        -(c_v * e / d)
    } else {
        c_v * e / d
    };
    let middle = if which == 3 {
        beta * (v + omega) * k
    } else {
        beta * (v + omega) / alpha * k
    };
    let psi = first + alpha * omega / d + middle + last;
    let ultimate = psi / beta;
    let transient = (v + omega) * lambda / alpha;
    Prop3Enclosures {
        psi,
        psi_limit: (mu - delta) / two,
        ultimate,
        transient,
        epsilon: ultimate.max(transient),
    }
}

fn dropped_delta(c: &VehicleClass, g: &Gains) -> Prop3Enclosures {
    closed_form(c, g, 1)
}
fn flipped_sign(c: &VehicleClass, g: &Gains) -> Prop3Enclosures {
    closed_form(c, g, 2)
}
fn lambda_term_without_its_alpha(c: &VehicleClass, g: &Gains) -> Prop3Enclosures {
    closed_form(c, g, 3)
}
fn closed_form_speed_with_mu_minus_delta(c: &VehicleClass, g: &Gains) -> Prop3Enclosures {
    closed_form(c, g, 4)
}

fn speed_bound_with_mu_minus_delta(mu: f64, delta: f64, alpha: f64, beta: f64) -> SaturationLevels {
    let l = tether_design::saturation_levels(mu, delta, alpha, beta);
    SaturationLevels {
        speed_bound: (mu - delta) / (2.0 * alpha),
        ..l
    }
}

fn levels_above_mu(mu: f64, delta: f64, alpha: f64, beta: f64) -> SaturationLevels {
    SaturationLevels {
        speed_bound: (mu + delta) / (2.0 * alpha),
        error_saturation: (mu - delta) / (2.0 * beta) * (1.0 + 1e-9),
    }
}

fn three_epsilon(r: f64, big_r: Option<f64>, v: Variant, eps: f64) -> GuaranteeRadii {
    let right = GuaranteeRadii::new(r, big_r, v, eps);
    GuaranteeRadii {
        least_sensing: r + (v.sensing_inflation() - 1.0) * eps,
        ..right
    }
}

fn r_p_one_epsilon(r: f64, big_r: Option<f64>, v: Variant, eps: f64) -> GuaranteeRadii {
    GuaranteeRadii {
        virtual_safety: r + eps,
        ..GuaranteeRadii::new(r, big_r, v, eps)
    }
}

fn not_antisymmetric(x: &[Interval], y: &[Interval], a2: Interval, b2: Interval) -> Vec<Interval> {
    // The gradient of agent x picks up a drift in x's own position.
    model::pair_gradient(x, y, a2, b2)
        .into_iter()
        .zip(x)
        .map(|(g, xi)| g + point(1e-3) * *xi)
        .collect()
}

fn perturbation_along_g(n: usize, _l: usize) -> Vec<f64> {
    let mut j = vec![0.0; n * n];
    for k in 0..n {
        j[k * n + k] = 1.0;
    }
    j
}

fn perturbation_half_turned(n: usize, l: usize) -> Vec<f64> {
    // v_l = +Σ g_k instead of −Σ: J_l is then symmetric off the diagonal.
    let mut j = model::perturbation_matrix(n, l);
    for k in (0..n).filter(|&k| k != l) {
        j[l * n + k] = 1.0;
    }
    j
}

fn barrier_without_square(s: Interval, a2: Interval, b2: Interval) -> Interval {
    // min{0, ratio} without the square: negative inside R_p.
    ((s - b2) / (s - a2)).min(point(0.0))
}

fn certificate_with(model: Model) -> tether_verify::certificate::TeamCertificate {
    // A class with a disturbance, so that every term of ψ and of Prop. 1 matters,
    // at Prop. 3's optimal gains (where its whole chain holds for Tether's formulas).
    let text = "safety_radius = 0.3\nsensing_radius = 8.5\n[[class]]\nname = \"c\"\n\
                count = 2\naccel_bound = 12.5\ndisturbance_bound = 1.0\n\
                desired_speed_bound = 0.2\nplanner_speed = 0.5\n";
    let team = Team::from_toml_str(text, Path::new("mutant.toml")).unwrap();
    certify(
        &team,
        &Request {
            optimality: false,
            bound: tether_design::Bound::Prop3,
            ..Request::new(Settings {
                budget: 20_000,
                model,
            })
        },
    )
}

#[test]
fn tethers_own_formulas_certify_every_obligation() {
    let cert = certificate_with(Model::tether());
    for (_, o) in cert.obligations() {
        assert!(o.status.is_certified(), "{}: {:?}", o.name, o.status);
    }
    assert!(cert.certified);
}

#[test]
fn every_mutant_breaks_some_obligation() {
    let base = Model::tether();
    let mutants: Vec<(&str, Model, &str)> = vec![
        (
            "ψ without its Δ term",
            Model {
                closed_form: dropped_delta,
                ..base
            },
            "prop3-closed-form",
        ),
        (
            "ψ with α v̄ E/D negated",
            Model {
                closed_form: flipped_sign,
                ..base
            },
            "prop3-closed-form",
        ),
        (
            "the λ-term without its 1/α (the paper's extracted text)",
            Model {
                closed_form: lambda_term_without_its_alpha,
                ..base
            },
            "prop3-closed-form",
        ),
        (
            "v̄ written with μ − Δ in the closed form",
            Model {
                closed_form: closed_form_speed_with_mu_minus_delta,
                ..base
            },
            "prop3-closed-form",
        ),
        (
            "v̄ written with μ − Δ in the controller",
            Model {
                levels: speed_bound_with_mu_minus_delta,
                ..base
            },
            "prop1-speed-invariance",
        ),
        (
            "saturation levels adding up above μ",
            Model {
                levels: levels_above_mu,
                ..base
            },
            "input-bound",
        ),
        (
            "r + 3ε where 4ε belongs",
            Model {
                radii: three_epsilon,
                ..base
            },
            "radii-rule",
        ),
        (
            "r_p = r + ε",
            Model {
                radii: r_p_one_epsilon,
                ..base
            },
            "radii-rule",
        ),
        (
            "a barrier gradient that is not antisymmetric",
            Model {
                pair_gradient: not_antisymmetric,
                ..base
            },
            "gradient-antisymmetric",
        ),
        (
            "η along g",
            Model {
                perturbation: perturbation_along_g,
                ..base
            },
            "perturbation-perpendicular",
        ),
        (
            "η's rule with v_l's sign flipped",
            Model {
                perturbation: perturbation_half_turned,
                ..base
            },
            "perturbation-perpendicular",
        ),
        (
            "a barrier without its square",
            Model {
                barrier: barrier_without_square,
                ..base
            },
            "barrier-grows",
        ),
    ];
    for (what, model, expected) in mutants {
        let cert = certificate_with(model);
        // A controller whose v̄ is written with μ − Δ breaks Prop. 1, but the peak
        // certificate models the saturations it holds, and for this class they
        // still keep the loop linear: the guarantee stands on that certificate.
        // Every other mutant is a wrong formula the guarantee needs.
        if expected != "prop1-speed-invariance" {
            assert!(!cert.certified, "{what}: still certified");
        }
        let failing: Vec<&str> = cert
            .obligations()
            .filter(|(_, o)| !o.status.is_certified())
            .map(|(_, o)| o.name)
            .collect();
        assert!(
            failing.contains(&expected),
            "{what}: expected {expected} to fail, failing: {failing:?}"
        );
        let o = cert
            .obligations()
            .find(|(_, o)| o.name == expected)
            .unwrap()
            .1;
        assert!(
            matches!(o.status, tether_verify::obligation::Status::Violated { .. }),
            "{what}: {expected} is {:?}, not violated",
            o.status
        );
    }
}

/// A violated verdict's witness, re-evaluated here from the obligation's
/// statement (not through the obligation's own objective), is violated.
#[test]
fn witnesses_re_evaluate_as_violated() {
    use tether_verify::obligation::Status;
    // Prop. 1 under the μ − Δ controller: at the witness (m, c, ‖d‖/Δ, c_d, Δ) the
    // derivative plus v̄(Δ − ‖d‖) is positive.
    let model = Model {
        levels: speed_bound_with_mu_minus_delta,
        ..Model::tether()
    };
    let cert = certificate_with(model);
    let class = &cert.classes[0];
    let (g, l) = (class.gains.unwrap(), class.levels.unwrap());
    let o = class
        .obligations
        .iter()
        .find(|o| o.name == "prop1-speed-invariance")
        .unwrap();
    let Status::Violated { witness, .. } = &o.status else {
        panic!("{:?}", o.status)
    };
    let (m, c, theta, cd, delta) = (witness[0], witness[1], witness[2], witness[3], witness[4]);
    let v = point(l.speed_bound);
    let n = point(theta) * point(delta);
    let f = -point(g.alpha) * v.sqr()
        + point(g.beta) * v * point(m) * point(c)
        + v * n * point(cd)
        + v * (point(delta) - n);
    assert!(f.inf() > 0.0, "{f:?} at {witness:?}");

    // (9) for the paper's published gains: ψ of the proof's chain, recomputed from
    // the closed form's terms at the witness, exceeds β ε̄.
    let team = Team::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/paper-sec-vi-published.toml"),
    )
    .unwrap();
    let cert = certify(
        &team,
        &Request {
            optimality: false,
            ..Request::new(Settings::default())
        },
    );
    let class = &cert.classes[0];
    let (g, l) = (class.gains.unwrap(), class.levels.unwrap());
    let o = class
        .obligations
        .iter()
        .find(|o| o.name == "condition-9")
        .unwrap();
    let Status::Violated { witness, .. } = &o.status else {
        panic!("{:?}", o.status)
    };
    let (delta, omega) = (point(witness[0]), point(witness[1]) + point(witness[2]));
    let (alpha, beta, lambda) = (point(g.alpha), point(g.beta), point(g.lambda));
    let v = point(l.speed_bound);
    let e = exp_neg(g.lambda);
    let d = point(1.0) - e;
    let psi = delta
        + alpha * omega / d
        + beta * (v + omega) / alpha * (point(1.0) - lambda * e / d)
        + alpha * v * e / d;
    assert!((psi - beta * point(l.error_saturation)).inf() > 0.0);
}
