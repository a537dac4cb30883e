//! Checks the shipped GA dataset (`policy/data/ga_dataset.json`) against issue 4's claims:
//! in every run the best individual beats the fixed tripod on the same fields and curvature,
//! on flat ground the best individual's realized curvature is within 25 % of the commanded
//! 0.2, 0.4 and 1.0, and every record is complete, with one mirror image per `c > 0` record.

use hexcpg_policy::ga::dataset::Dataset;

fn shipped() -> Dataset {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/ga_dataset.json");
    Dataset::load(std::path::Path::new(path)).unwrap()
}

#[test]
fn the_best_individual_beats_the_tripod_in_every_run() {
    let d = shipped();
    assert!(d.runs.len() >= 30, "the paper's 6 x 5 sweep");
    for r in &d.runs {
        let best = *r.best_fitness.last().unwrap();
        assert!(
            best > r.tripod_fitness,
            "h {} c {}: best {best} vs tripod {}",
            r.obstacle_height,
            r.curvature,
            r.tripod_fitness
        );
    }
}

#[test]
fn flat_ground_realizes_the_commanded_curvature_within_25_percent() {
    let d = shipped();
    for c in [0.2, 0.4, 1.0] {
        let r = d
            .runs
            .iter()
            .find(|r| r.obstacle_height == 0.0 && r.curvature == c && r.robot == "standard")
            .unwrap_or_else(|| panic!("no flat run for c = {c}"));
        let err = (r.best_realized_curvature - c) / c;
        assert!(
            err.abs() <= 0.25,
            "c = {c}: realized {} ({:+.0} %)",
            r.best_realized_curvature,
            100.0 * err
        );
    }
}

#[test]
fn records_are_complete_and_mirrored() {
    let d = shipped();
    assert!(!d.records.is_empty());
    for r in &d.records {
        assert_eq!(r.cpg.len(), 18);
        assert_eq!(r.pgm.expand().to_vec(), r.cpg);
    }
    let mirrored = d.records.iter().filter(|r| r.mirrored).count();
    let positive = d
        .records
        .iter()
        .filter(|r| !r.mirrored && r.curvature > 0.0 && r.robot == "standard")
        .count();
    assert_eq!(mirrored, positive, "one mirror image per c > 0 record");
}
