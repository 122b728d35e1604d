//! A few thousand seeded fuzzing cases (`tools/fuzz.rs` runs millions): every hostile task
//! file, option value, convexity or 6R request, damaged library or shard set and HTTP
//! request ends in a clear error or a finite, re-checked answer.

#[path = "../../tools/fuzz_cases.rs"]
mod fuzz_cases;

use crate::common::tiny_library;

#[test]
fn hostile_inputs_end_in_clear_errors_or_finite_answers() {
    let scratch = tempfile::tempdir().unwrap();
    let tally = fuzz_cases::run(0..3_000, 7, tiny_library(), scratch.path(), 60, &|_, _| {});
    assert!(tally.failures.is_empty(), "{:#?}", tally.failures);
    // The generator reaches every stage.
    assert!(tally.parsed > 300 && tally.described > 100, "{tally:?}");
    assert!(tally.answered > 5 && tally.libraries > 50, "{tally:?}");
    assert!(tally.convexity > 100 && tally.shard_sets > 50, "{tally:?}");
    assert!(tally.requests > 150, "{tally:?}");
}
