//! The fuzzer's harness on stable Rust: `hrrtc_guard::fuzz::one_input`
//! over a few hundred thousand deterministic inputs, random ones and
//! mutations of the harness's seeds, none of which may panic. A failure
//! names the input's number, and the run is the same every time, so it
//! can be replayed (and added to `fuzz/` as a regression input).
//!
//! `HRRTC_FUZZ_SEEDS=DIR` also writes the seeds to DIR, to start a
//! cargo-fuzz corpus from.

use hrrtc_guard::fuzz::{one_input, seeds};

/// SplitMix64: small, fast, and the same on every machine.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }

    fn byte(&mut self) -> u8 {
        self.next() as u8
    }
}

/// Bytes a parser is likeliest to mishandle: the ends of each width, the
/// ZMTP flags and the lengths around the greeting's and a command's.
const INTERESTING: [u8; 12] = [0, 1, 2, 3, 4, 5, 0x7f, 0x80, 0xff, 0xfe, 64, 255];

/// `input` changed in one to four ways: bits flipped, bytes set to an
/// interesting value, bytes inserted or removed, cut short, a piece
/// repeated, or another seed spliced in.
fn mutate(rng: &mut Rng, input: &[u8], seeds: &[Vec<u8>]) -> Vec<u8> {
    let mut v = input.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(8) {
            0 if at < v.len() => v[at] ^= 1 << rng.below(8),
            1 if at < v.len() => v[at] = INTERESTING[rng.below(INTERESTING.len())],
            2 => v.insert(at, rng.byte()),
            3 if at < v.len() => {
                v.remove(at);
            }
            4 => v.truncate(at),
            5 if at < v.len() => {
                let end = (at + 1 + rng.below(16)).min(v.len());
                let piece = v[at..end].to_vec();
                v.splice(at..at, piece);
            }
            6 => {
                let other = &seeds[rng.below(seeds.len())];
                let from = rng.below(other.len());
                v.truncate(at);
                v.extend_from_slice(&other[from..]);
            }
            // The first byte chooses the harness's part and options.
            _ if !v.is_empty() => v[0] = rng.byte(),
            _ => v.push(rng.byte()),
        }
    }
    v
}

#[test]
fn the_harness_survives_random_and_mutated_inputs() {
    let seeds = seeds();
    if let Some(dir) = std::env::var_os("HRRTC_FUZZ_SEEDS") {
        std::fs::create_dir_all(&dir).unwrap();
        for (i, s) in seeds.iter().enumerate() {
            std::fs::write(std::path::Path::new(&dir).join(format!("seed-{i:02}")), s).unwrap();
        }
    }
    for s in &seeds {
        one_input(s);
    }
    let mut rng = Rng(0x6872_7274_632d_6775); // "hrrtc-gu"
    let random = 200_000;
    let mutated = 100_000;
    for n in 0..random + mutated {
        let input = if n < random {
            let longest = if rng.below(4) == 0 { 1200 } else { 160 };
            let len = rng.below(longest);
            (0..len).map(|_| rng.byte()).collect::<Vec<_>>()
        } else {
            let seed = &seeds[rng.below(seeds.len())];
            mutate(&mut rng, seed, &seeds)
        };
        let run = std::panic::catch_unwind(|| one_input(&input));
        assert!(run.is_ok(), "input {n} panicked: {input:02x?}");
    }
}
