//! Reading input files with a size cap: a scenario, team or campaign file is text
//! of at most [`MAX_INPUT_BYTES`], so that `/dev/zero` or a mistyped path to a
//! disk image is refused with the limit named instead of filling memory.

use std::io::Read;
use std::path::Path;

/// The largest input file Tether reads: 64 MiB (a scenario listing 100,000
/// vehicles as tables is about 10 MiB; generators describe larger teams in a line).
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// The text of the file at `path`, read to at most [`MAX_INPUT_BYTES`]: a longer
/// file (or an endless one) is an `InvalidData` error naming the limit, as is a
/// file that is not UTF-8.
pub fn read_input(path: &Path) -> std::io::Result<String> {
    let file = std::fs::File::open(path)?;
    let mut bytes = Vec::new();
    file.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "larger than the {} MiB an input file may be (is it the file you meant?)",
                MAX_INPUT_BYTES >> 20
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|_| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            "not UTF-8 text (an input file is TOML)",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_endless_input_is_refused_at_the_limit() {
        let err = read_input(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(err.kind(), std::io::ErrorKind::InvalidData);
        assert!(err.to_string().contains("64 MiB"), "{err}");
    }

    #[test]
    fn text_within_the_limit_reads_and_binary_is_refused() {
        let dir = std::env::temp_dir().join(format!("tether-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (text, binary) = (dir.join("a.toml"), dir.join("b.bin"));
        std::fs::write(&text, "x = 1\n").unwrap();
        std::fs::write(&binary, [0xff, 0xfe, 0x00]).unwrap();
        assert_eq!(read_input(&text).unwrap(), "x = 1\n");
        assert!(
            read_input(&binary)
                .unwrap_err()
                .to_string()
                .contains("UTF-8")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
