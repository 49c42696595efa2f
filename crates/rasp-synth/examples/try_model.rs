//! Runs the synthesis on a model file and prints the verdict (a development aid).

fn main() {
    let path = std::env::args().nth(1).expect("usage: try_model FILE");
    let source = std::fs::read_to_string(&path).expect("readable file");
    let model = match rasp_dsl::parse_model(&source, &path) {
        Ok(m) => m,
        Err(d) => {
            eprintln!("{}", d.render(&source, &path, false));
            std::process::exit(1);
        }
    };
    let t = std::time::Instant::now();
    let s = rasp_synth::synthesize(&model, &rasp_synth::SynthConfig::default())
        .expect("synthesis runs");
    let report = rasp_synth::report::report_json(&s, &model.name, &path, std::time::Duration::ZERO);
    println!("{}", serde_json::to_string_pretty(&report).unwrap());
    eprintln!("total {:?}", t.elapsed());
}
