//! `tether certify --check`: a recorded certificate re-derived from its own
//! inputs by the installed Tether, claim by claim.
//!
//! The inputs come first: each file's SHA-256 and the hash over all must match
//! their recorded text, or the inputs changed: that is the answer, and nothing is
//! re-derived from an edited input. Then every field of the report is
//! derived again and compared with the recorded one (numbers within a relative
//! 1e-9, for last-digit drift across builds; everything else exactly), except the
//! date and the provenance, which say when and by what it was written.

use serde_json::Value;

use super::derive::{Certification, CertifyInput, certify_team};
use super::evidence::Progress;
use super::inputs::{inputs_hash, sha256_hex};
use super::model::CertificateReport;
use crate::Real;
use crate::error::ReportError;

/// One claim that no longer holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// The claim, as a path into the report (`obligations[rotorcraft-2kg/condition-9].margin`).
    pub claim: String,
    /// What the certificate records.
    pub recorded: String,
    /// What Tether derives now.
    pub derived: String,
}

/// Numbers agree within this relative difference.
const TOLERANCE: Real = 1e-9;

/// How an array element is named in a path: its `id`, else its `name`, else its
/// `quantity`, else `kind certificate class` (a fix), else its index.
fn element_name(v: &Value, k: usize) -> String {
    for key in ["id", "name", "path", "quantity"] {
        if let Some(s) = v.get(key).and_then(Value::as_str) {
            return s.to_owned();
        }
    }
    if let (Some(kind), Some(cert)) = (
        v.get("kind").and_then(Value::as_str),
        v.get("certificate").and_then(Value::as_str),
    ) {
        let class = v.get("class").and_then(Value::as_str).unwrap_or("team");
        return format!("{kind} {cert} {class}");
    }
    k.to_string()
}

fn numbers_agree(a: &serde_json::Number, b: &serde_json::Number) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y || (x - y).abs() <= TOLERANCE * x.abs().max(y.abs()),
        _ => a == b,
    }
}

fn short(v: &Value) -> String {
    let s = v.to_string();
    if s.chars().count() > 160 {
        format!("{}…", s.chars().take(160).collect::<String>())
    } else {
        s
    }
}

fn walk(path: &str, recorded: &Value, derived: &Value, out: &mut Vec<Difference>) {
    match (recorded, derived) {
        (Value::Object(a), Value::Object(b)) => {
            let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                walk(
                    &p,
                    a.get(k).unwrap_or(&Value::Null),
                    b.get(k).unwrap_or(&Value::Null),
                    out,
                );
            }
        }
        (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
            for (k, (x, y)) in a.iter().zip(b).enumerate() {
                walk(&format!("{path}[{}]", element_name(y, k)), x, y, out);
            }
        }
        (Value::Number(a), Value::Number(b)) if numbers_agree(a, b) => {}
        (a, b) if a == b => {}
        (a, b) => out.push(Difference {
            claim: path.to_owned(),
            recorded: short(a),
            derived: short(b),
        }),
    }
}

/// The claims of `recorded` that differ from `derived` (the date, the provenance
/// and the recordings written beside it aside).
pub fn compare(recorded: &CertificateReport, derived: &CertificateReport) -> Vec<Difference> {
    let strip = |r: &CertificateReport| {
        let mut v = serde_json::to_value(r).expect("a report is always serialisable");
        if let Some(m) = v.as_object_mut() {
            m.remove("date");
            m.remove("tether");
            m.remove("traces");
        }
        v
    };
    let mut out = Vec::new();
    walk("", &strip(recorded), &strip(derived), &mut out);
    out
}

/// A recorded certificate checked: the report as recorded, the claims that no
/// longer hold (empty: every claim holds), and the re-derivation (absent when an
/// input changed, since nothing is derived from an edited input).
#[derive(Debug, Clone)]
pub struct Checked {
    /// The report as recorded.
    pub recorded: CertificateReport,
    /// Every claim that no longer holds.
    pub differences: Vec<Difference>,
    /// The certification derived again from the recorded inputs.
    pub derived: Option<Certification>,
}

impl Checked {
    /// The differences between a report written beside the certificate (`name`:
    /// `report.md` or `report.html`, its `text`) and the same report rendered again
    /// from the checked certificate with the derived plots: the first line that
    /// differs, or none. The date is the certificate's, so everything is compared.
    /// Nothing is compared (none) while a claim of the certificate fails.
    pub fn report_difference(&self, name: &str, text: &str) -> Option<Difference> {
        let derived = self
            .derived
            .as_ref()
            .filter(|_| self.differences.is_empty())?;
        let page = Certification {
            report: self.recorded.clone(),
            ..derived.clone()
        };
        let rendered = match name {
            "report.html" => super::html::html(&page),
            _ => super::markdown::markdown(&page),
        };
        if rendered == text {
            return None;
        }
        let (mut a, mut b) = (text.lines(), rendered.lines());
        let mut line = 1;
        loop {
            match (a.next(), b.next()) {
                (Some(x), Some(y)) if x == y => line += 1,
                (x, y) => {
                    return Some(Difference {
                        claim: format!("{name} line {line} (the report was edited)"),
                        recorded: short(&Value::String(x.unwrap_or("(end of file)").into())),
                        derived: short(&Value::String(y.unwrap_or("(end of file)").into())),
                    });
                }
            }
        }
    }
}

/// Reads the certificate at `path` (its `text`) and re-derives it.
/// `Err`: not a certificate this Tether reads.
pub fn check(text: &str, path: &str, progress: &dyn Progress) -> Result<Checked, ReportError> {
    let recorded: CertificateReport =
        serde_json::from_str(text).map_err(|e| ReportError::Recorded {
            path: path.to_owned(),
            why: format!("not a Tether certificate: {e}"),
        })?;
    if recorded.format != super::model::FORMAT {
        return Err(ReportError::Recorded {
            path: path.to_owned(),
            why: format!(
                "format `{}`: this Tether reads `{}`",
                recorded.format,
                super::model::FORMAT
            ),
        });
    }
    let mut out = Vec::new();
    let i = &recorded.inputs;
    for (k, f) in std::iter::once(&i.team).chain(&i.scenarios).enumerate() {
        let now = sha256_hex(f.text.as_bytes());
        if now != f.sha256 {
            let which = if k == 0 {
                "inputs.team".to_owned()
            } else {
                format!("inputs.scenarios[{}]", f.path)
            };
            out.push(Difference {
                claim: format!("{which}.sha256 (the input changed)"),
                recorded: f.sha256.clone(),
                derived: now,
            });
        }
    }
    let hash = inputs_hash(
        &i.team,
        &i.scenarios,
        i.seed,
        (i.cases, i.property_cases),
        i.control_rate,
    );
    if hash != i.hash {
        out.push(Difference {
            claim: "inputs.hash (the inputs changed)".into(),
            recorded: i.hash.clone(),
            derived: hash,
        });
    }
    // An input that changed is the answer: its claims were derived from another
    // text, and re-deriving them from the edited one could only fail in ways that
    // say nothing about the certificate (an edit that does not parse).
    if !out.is_empty() {
        return Ok(Checked {
            recorded,
            differences: out,
            derived: None,
        });
    }
    let input = CertifyInput {
        team: (i.team.path.clone(), i.team.text.clone()),
        scenarios: i
            .scenarios
            .iter()
            .map(|s| (s.path.clone(), s.text.clone()))
            .collect(),
        seed: i.seed,
        cases: i.cases,
        property_cases: i.property_cases,
        control_rate: i.control_rate,
    };
    let derived = certify_team(&input, progress)?;
    out.extend(compare(&recorded, &derived.report));
    Ok(Checked {
        recorded,
        differences: out,
        derived: Some(derived),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paths_name_elements_by_id_and_numbers_get_a_tolerance() {
        let a =
            json!({"obligations": [{"id": "c/x", "margin": 1.0}, {"id": "team/y", "margin": 2.0}]});
        let b = json!({"obligations": [{"id": "c/x", "margin": 1.0 + 1e-12}, {"id": "team/y", "margin": 2.5}]});
        let mut out = Vec::new();
        walk("", &a, &b, &mut out);
        assert_eq!(out.len(), 1, "{out:?}");
        assert_eq!(out[0].claim, "obligations[team/y].margin");
        assert_eq!(
            (out[0].recorded.as_str(), out[0].derived.as_str()),
            ("2.0", "2.5")
        );
        // A missing field and a changed word are differences too.
        let mut out = Vec::new();
        walk(
            "",
            &json!({"a": true, "b": "x"}),
            &json!({"b": "y"}),
            &mut out,
        );
        let claims: Vec<&str> = out.iter().map(|d| d.claim.as_str()).collect();
        assert_eq!(claims, ["a", "b"]);
    }
}
