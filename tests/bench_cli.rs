//! `touchdown bench`'s arguments: what cannot be measured is refused before any bed is
//! poured (a bad value must not cost the minute a pour takes, nor run a skewed protocol).

mod common;

use common::cli::touchdown;

#[test]
fn a_pause_that_is_not_a_sane_number_of_seconds_is_refused_by_name() {
    for bad in ["--pause=-1", "--pause=nan", "--pause=inf", "--pause=61"] {
        let (ok, _, err) = touchdown(&["bench", "bed", "--vs-liggghts", bad]);
        assert!(!ok, "{bad} was accepted");
        assert!(
            err.contains("--pause must be between 0 and 60 s"),
            "{bad}: the error does not name the limit: {err}"
        );
    }
}
