//! The paper's experiments at a tiny scale, as a user runs them: `gaitmap-experiments maps`
//! (spawning real `gaitmap-master` runs), `adapt` interrupted and continued and with both
//! presets, `stats`, `figures` and `gait` (a named gait and an adapted one drawn from its map).

use gaitmap_e2e::{binary, scratch, succeeded};
use std::path::Path;
use std::process::{Command, Output};

fn experiments(args: &[&str]) -> Output {
    Command::new(binary("gaitmap-experiments"))
        .args(args)
        .output()
        .expect("gaitmap-experiments runs")
}

fn lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn maps_adaptation_statistics_and_figures_at_a_small_scale() {
    let dir = scratch("experiments");
    let exp = dir.join("exp");
    let exp_s = exp.to_str().unwrap();
    let cache = dir.join("cache");
    let maps = [
        "maps",
        exp_s,
        "--sizes",
        "100,200",
        "--repeats",
        "2",
        "--",
        "--budget",
        "4000",
        "--batch-size",
        "200",
        "--duration",
        "1",
        "--cvt-cache",
        cache.to_str().unwrap(),
    ];
    let out = succeeded(&experiments(&maps));
    assert_eq!(out.matches(": built").count(), 4, "{out}");
    let quality = lines(&exp.join("quality.csv"));
    assert_eq!(quality.len(), 5, "a header and 4 maps: {quality:?}");
    assert!(quality[1].starts_with("100,100-seed1,1,"));
    // The same command again: every map is finished, nothing is rebuilt.
    let again = succeeded(&experiments(&maps));
    assert_eq!(again.matches("already finished").count(), 4, "{again}");

    // Adaptation: the tripod and 4 maps, each under S0 and the 21 damage combinations.
    succeeded(&experiments(&["adapt", exp_s]));
    let records = exp.join("adaptation/records.jsonl");
    let all = lines(&records);
    assert_eq!(all.len(), 22 + 4 * 22);
    // An interruption: the last 10 records never got written, the one before is torn.
    let kept = &all[..all.len() - 10];
    let mut text = kept[..kept.len() - 1].join("\n") + "\n";
    text.push_str(&kept[kept.len() - 1][..20]);
    std::fs::write(&records, text).unwrap();
    let resumed = succeeded(&experiments(&["adapt", exp_s]));
    assert!(
        resumed.contains(&format!(
            "11 cases run, {} already recorded",
            all.len() - 11
        )),
        "{resumed}"
    );
    let mut before = all.clone();
    let mut after = lines(&records);
    before.sort();
    after.sort();
    assert_eq!(before, after, "the resumed experiment has the same records");
    let trials = lines(&exp.join("adaptation/trials_200.dat"));
    assert_eq!(
        trials.len(),
        1 + 22,
        "a comment and one row per combination"
    );
    assert!(trials[1..].iter().all(|row| row.split(' ').count() == 2));
    let csv = lines(&exp.join("adaptation/cases.csv"));
    assert_eq!(csv.len(), 1 + all.len());
    let tripod = lines(&exp.join("adaptation/performance_tripod.dat"));
    assert_eq!(
        tripod.len(),
        1 + 22,
        "a comment and one row per combination"
    );
    assert!(
        tripod[1..]
            .iter()
            .all(|row| row.parse::<f64>().is_ok_and(|d| d >= 0.0)),
        "the tripod table is clipped at 0: {tripod:?}"
    );

    // The other preset goes to its own directory and reruns nothing of the first.
    let cully = succeeded(&experiments(&["adapt", exp_s, "--preset", "cully2015"]));
    assert!(
        cully.contains(&format!("{} cases run, 0 already recorded", all.len())),
        "{cully}"
    );
    assert!(cully.contains("adaptation-cully2015"), "{cully}");
    let cully_records = lines(&exp.join("adaptation-cully2015/records.jsonl"));
    assert_eq!(cully_records.len(), all.len());
    assert!(
        cully_records
            .iter()
            .filter(|r| r.contains("\"adapted\""))
            .all(|r| !r.contains("\"trials\":0,")),
        "every adapted case ran trials"
    );
    assert_eq!(
        lines(&records).len(),
        all.len(),
        "mailer2021's records are untouched"
    );

    let stats = succeeded(&experiments(&["stats", exp_s]));
    assert!(stats.contains("M-BOA preset mailer2021") && stats.contains("M-BOA preset cully2015"));
    assert!(lines(&exp.join("stats-cully2015.md"))[0].contains("cully2015"));
    assert!(
        stats.contains("| speed (m/s) | S1-S4 | adapted 100 | tripod | 42 | 21 |"),
        "{stats}"
    );
    assert!(stats.contains("| trials | S4 | 100 | 200 |"), "{stats}");
    assert!(
        stats.contains("| speed (m/s) | S1-S3 | 100 | 200 | 30 | 30 |"),
        "{stats}"
    );
    assert!(stats.contains("Groupings:"), "{stats}");
    assert!(lines(&exp.join("stats.csv"))[0].ends_with(",t,df,p"));

    let figures = succeeded(&experiments(&["figures", exp_s]));
    for name in [
        "progress",
        "quality",
        "adaptation_speed",
        "adaptation_trials",
    ] {
        let png = std::fs::read(exp.join(format!("figures/{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        let svg = std::fs::read_to_string(exp.join(format!("figures/{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("niches"), "{name}.svg");
        assert!(figures.contains(&format!("{name}.svg")));
    }
    let speed_svg = std::fs::read_to_string(exp.join("figures/adaptation_speed.svg")).unwrap();
    assert!(speed_svg.contains("tripod, mean speed") && speed_svg.contains("speed (m/s)"));
    assert!(speed_svg.contains("(mailer2021)"));
    let cully_svg =
        std::fs::read_to_string(exp.join("figures/adaptation_speed-cully2015.svg")).unwrap();
    assert!(cully_svg.contains("(cully2015)"));
    assert!(exp.join("figures/adaptation_trials-cully2015.png").exists());

    let stem = dir.join("tripod");
    succeeded(&experiments(&[
        "gait",
        "tripod",
        "--failed-legs",
        "1",
        "--duration",
        "1",
        "--out",
        stem.to_str().unwrap(),
    ]));
    let diagram = std::fs::read_to_string(dir.join("tripod_diagram.svg")).unwrap();
    assert!(diagram.contains("leg 1 (failed)") && diagram.contains("time (s)"));
    assert!(dir.join("tripod_path.png").exists());
    // The fastest gait M-BOA found under damage, drawn from its map by niche (at this tiny
    // budget most maps hold only the origin niche's infeasible elite).
    let fastest = all
        .iter()
        .map(|line| serde_json::from_str::<serde_json::Value>(line).unwrap())
        .filter(|r| r["kind"] == "adapted" && r["failed_legs"] != "none")
        .max_by(|a, b| {
            let speed = |r: &serde_json::Value| r["speed_m_per_s"].as_f64().unwrap();
            speed(a).total_cmp(&speed(b))
        })
        .expect("adapted records");
    assert!(
        fastest["speed_m_per_s"].as_f64().unwrap() > 0.0,
        "{fastest}"
    );
    let niche = fastest["best_niche"].to_string();
    let legs = fastest["failed_legs"].as_str().unwrap().to_string();
    let map = exp.join("maps").join(fastest["map"].as_str().unwrap());
    let adapted = dir.join("adapted");
    succeeded(&experiments(&[
        "gait",
        "--map",
        map.to_str().unwrap(),
        "--niche",
        &niche,
        "--failed-legs",
        &legs,
        "--duration",
        "1",
        "--out",
        adapted.to_str().unwrap(),
    ]));
    let diagram = std::fs::read_to_string(dir.join("adapted_diagram.svg")).unwrap();
    let first_failed = legs.split(',').next().unwrap();
    assert!(diagram.contains(&format!("niche {niche}")));
    assert!(
        diagram.contains(&format!("leg {first_failed} (failed)")),
        "{legs}"
    );
    let small_map = exp.join("maps/100-seed1");
    let out_of_range = experiments(&[
        "gait",
        "--map",
        small_map.to_str().unwrap(),
        "--niche",
        "100",
    ]);
    assert!(!out_of_range.status.success());
    assert!(
        String::from_utf8_lossy(&out_of_range.stderr)
            .starts_with("error: --niche 100 is out of range: map 100-seed1 has niches 0 to 99"),
        "{}",
        String::from_utf8_lossy(&out_of_range.stderr)
    );
    let bad = experiments(&["gait", "--genome", "0.5,2"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).starts_with("error: the genome is invalid"));
}
