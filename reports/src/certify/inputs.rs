//! The inputs of a certification as recorded: each file verbatim with its
//! SHA-256, the seeds, one hash over everything, Tether's version and commit, and
//! the date.

use sha2::{Digest, Sha256};

use super::model::{InputFile, Inputs, Provenance};
use crate::Real;

/// Lower-case hex of SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A file as recorded.
pub fn input_file(path: &str, text: &str) -> InputFile {
    InputFile {
        path: path.to_owned(),
        sha256: sha256_hex(text.as_bytes()),
        text: text.to_owned(),
    }
}

/// The hash over every input: each file's path and text (length-prefixed, so no
/// two different inputs concatenate alike), then the seed, the case counts (the
/// campaign's, the property search's) and the control rate (its bits, or
/// `continuous`).
pub fn inputs_hash(
    team: &InputFile,
    scenarios: &[InputFile],
    seed: u64,
    cases: (u64, u64),
    control_rate: Option<Real>,
) -> String {
    let mut h = Sha256::new();
    h.update(b"tether-certificate-inputs/2\n");
    for f in std::iter::once(team).chain(scenarios) {
        for part in [f.path.as_bytes(), f.text.as_bytes()] {
            h.update((part.len() as u64).to_le_bytes());
            h.update(part);
        }
    }
    h.update(seed.to_le_bytes());
    h.update(cases.0.to_le_bytes());
    h.update(cases.1.to_le_bytes());
    match control_rate {
        Some(f) => {
            h.update(b"rate");
            h.update(f.to_bits().to_le_bytes());
        }
        None => h.update(b"continuous"),
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The recorded inputs.
pub fn inputs(
    team: InputFile,
    scenarios: Vec<InputFile>,
    seed: u64,
    cases: (u64, u64),
    control_rate: Option<Real>,
) -> Inputs {
    let hash = inputs_hash(&team, &scenarios, seed, cases, control_rate);
    Inputs {
        team,
        scenarios,
        seed,
        cases: cases.0,
        property_cases: cases.1,
        control_rate,
        hash,
    }
}

/// This build of Tether: the workspace version and the commit `build.rs` read with
/// `git rev-parse HEAD` (`unknown` outside a git checkout).
pub fn provenance() -> Provenance {
    Provenance {
        version: env!("CARGO_PKG_VERSION").to_owned(),
        commit: env!("TETHER_COMMIT").to_owned(),
    }
}

/// `seconds` since the Unix epoch as UTC RFC 3339, `YYYY-MM-DDThh:mm:ssZ`
/// (the civil-from-days algorithm of Howard Hinnant's `chrono`-compatible notes).
pub fn rfc3339(seconds: u64) -> String {
    let days = (seconds / 86_400) as i64;
    let rem = seconds % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Now, UTC, RFC 3339.
pub fn now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    rfc3339(secs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_match_known_instants() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00Z");
        // `date -u -d @951782400` (a leap day) and `@1797457200`.
        assert_eq!(rfc3339(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(rfc3339(1_797_457_200), "2026-12-16T21:40:00Z");
        assert_eq!(rfc3339(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn sha256_of_a_known_string() {
        // FIPS 180-2's "abc".
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn the_inputs_hash_sees_every_input() {
        const K: Option<Real> = Some(1000.0);
        let team = input_file("t.toml", "a = 1\n");
        let base = inputs_hash(&team, &[], 1, (10, 5), K);
        assert_ne!(
            base,
            inputs_hash(&input_file("t.toml", "a = 2\n"), &[], 1, (10, 5), K)
        );
        assert_ne!(
            base,
            inputs_hash(&input_file("u.toml", "a = 1\n"), &[], 1, (10, 5), K)
        );
        assert_ne!(base, inputs_hash(&team, &[], 2, (10, 5), K));
        assert_ne!(base, inputs_hash(&team, &[], 1, (11, 5), K));
        assert_ne!(base, inputs_hash(&team, &[], 1, (10, 6), K));
        assert_ne!(
            base,
            inputs_hash(&team, &[input_file("s", "")], 1, (10, 5), K)
        );
        assert_ne!(base, inputs_hash(&team, &[], 1, (10, 5), Some(500.0)));
        assert_ne!(base, inputs_hash(&team, &[], 1, (10, 5), None));
        assert_eq!(base, inputs_hash(&team.clone(), &[], 1, (10, 5), K));
    }
}
