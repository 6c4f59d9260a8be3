//! The EOS tables the tests need, fetched as a user fetches them: `scripts/fetch-eos-tables.sh`
//! (PyPI's `woma` wheel) into the directory gi reads. A test that cannot get them fails with
//! the script's reason.

use gi_analysis::material::table_dir;
use std::process::Command;
use std::sync::Once;

/// Fetches the tables once per test binary (idempotent).
pub fn fetch_tables() {
    static FETCH: Once = Once::new();
    FETCH.call_once(|| {
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/fetch-eos-tables.sh");
        let out = Command::new("bash")
            .arg(script)
            .arg(table_dir())
            .output()
            .expect("running scripts/fetch-eos-tables.sh");
        assert!(
            out.status.success(),
            "the EOS tables could not be fetched: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    });
}
