//! Every input file is read with a size limit (issue 21, item 9): an endless file
//! (`/dev/zero`) or one a byte over its kind's limit is refused naming the file and the
//! limit; a file exactly at the limit is read, and accepted or refused for its content.

use std::path::Path;

use ssrl_lab::SimError;
use ssrl_lab::experiment_file::Loaded;
use ssrl_lab::input::{EXPERIMENT_FILE_LIMIT, SNAPSHOT_LIMIT, read_limited};
use ssrl_lab::sweep::Sweep;

/// A valid experiment file of exactly `len` bytes: a tiny experiment padded with a
/// comment.
fn experiment_text(len: usize) -> String {
    let head = "trials = 30\nlifetimes = 2\n#";
    let mut text = head.to_string();
    text.push_str(&"x".repeat(len - head.len() - 1));
    text.push('\n');
    assert_eq!(text.len(), len);
    text
}

fn assert_too_large(result: Result<impl std::fmt::Debug, SimError>, path: &Path, limit: u64) {
    match result {
        Err(e @ SimError::InputTooLarge { .. }) => {
            let message = e.to_string();
            assert!(
                message.contains(&path.display().to_string())
                    && message.contains(&format!("larger than {limit} bytes")),
                "{message}"
            );
            assert_eq!(e.exit_code(), 2);
        }
        other => panic!("{}: expected InputTooLarge, got {other:?}", path.display()),
    }
}

#[test]
fn an_endless_file_is_refused_not_read_forever() {
    let zero = Path::new("/dev/zero");
    assert_too_large(read_limited(zero, 16), zero, 16);
    assert_too_large(Loaded::read(zero), zero, EXPERIMENT_FILE_LIMIT);
    assert_too_large(Sweep::load(zero), zero, EXPERIMENT_FILE_LIMIT);
    assert_too_large(read_limited(zero, SNAPSHOT_LIMIT), zero, SNAPSHOT_LIMIT);
}

#[test]
fn an_experiment_file_one_byte_over_the_limit_is_refused_and_one_at_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let limit = EXPERIMENT_FILE_LIMIT as usize;
    let at = dir.path().join("at.toml");
    std::fs::write(&at, experiment_text(limit)).unwrap();
    let experiment = Loaded::read(&at).unwrap().resolve().unwrap();
    assert_eq!(experiment.spec.trials, 30);

    let over = dir.path().join("over.toml");
    std::fs::write(&over, experiment_text(limit + 1)).unwrap();
    assert_too_large(Loaded::read(&over), &over, EXPERIMENT_FILE_LIMIT);
    // A sweep's base experiment goes through the same reader.
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(&sweep, "experiment = \"over.toml\"\nseeds = [1]\n").unwrap();
    assert_too_large(Sweep::load(&sweep), &over, EXPERIMENT_FILE_LIMIT);
}

#[test]
fn the_snapshot_limit_is_the_largest_snapshot_the_host_can_read() {
    assert_eq!(
        SNAPSHOT_LIMIT as usize,
        ssrl_nostd::snapshot::max_len::<19, 2, { ssrl_lab::controller::HOST_WINDOW_CAPACITY }>()
    );
    let dir = tempfile::tempdir().unwrap();
    let at = dir.path().join("at.ssrl");
    std::fs::write(&at, vec![0u8; SNAPSHOT_LIMIT as usize]).unwrap();
    assert_eq!(
        read_limited(&at, SNAPSHOT_LIMIT).unwrap().len(),
        SNAPSHOT_LIMIT as usize
    );
    let over = dir.path().join("over.ssrl");
    std::fs::write(&over, vec![0u8; SNAPSHOT_LIMIT as usize + 1]).unwrap();
    assert_too_large(read_limited(&over, SNAPSHOT_LIMIT), &over, SNAPSHOT_LIMIT);

    // As `learner.start`: refused for its content at the limit, for its size above.
    let start = |file: &Path| {
        let text = format!(
            "trials = 30\n[learner]\nstart = {:?}\n",
            file.display().to_string()
        );
        Loaded::from_str("start.toml", &text)
            .unwrap()
            .resolve()
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let at_message = start(&at);
    assert!(
        at_message.contains("learner.start") && at_message.contains("is refused"),
        "{at_message}"
    );
    assert!(!at_message.contains("larger than"), "{at_message}");
    for file in [over.as_path(), Path::new("/dev/zero")] {
        let message = start(file);
        assert!(
            message.contains("learner.start")
                && message.contains(&format!("larger than {SNAPSHOT_LIMIT} bytes")),
            "{message}"
        );
    }
}
