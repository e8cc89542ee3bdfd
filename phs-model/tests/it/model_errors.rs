//! Golden tests: every mistake a person makes in a model file gets a message with the file,
//! line, column, the line itself and what to do. The expected texts live in
//! `phs-model/tests/golden/model_errors.txt`; `PHS_BLESS=1 cargo test -p phs-model --test it model_errors` rewrites it.

use phs_model::Model;

const BASE: &str = phs_testkit::mass_on_junction!();

fn cases() -> Vec<(&'static str, String)> {
    vec![
        ("block_definition_used_before_it_is_defined", "[parameters]\nk = 2.0\n\n[[element]]\nname = \"law\"\ntype = \"expression_block\"\ninputs = [\"x\", \"v\"]\nlocals = { e = \"1 - x\" }\noutputs = { F = \"k*e - P/v\", P = \"F*v\" }\n".to_owned()),
        ("bond_unknown_element", format!("{BASE}{}", "\n[[bond]]\nfrom = \"v\"\nto = \"masss\"\n")),
        ("bond_unknown_port", format!("{BASE}{}", "\n[[element]]\nname = \"lever\"\ntype = \"tf\"\nratio = 2.0\n\n[[bond]]\nfrom = \"v\"\nto = \"lever.2\"\n")),
        ("contact_between_not_a_bool", format!("{BASE}{}", "\n[[element]]\nname = \"wall\"\ntype = \"contact\"\nstiffness = 1e4\ngap = 0.1\nbetween = \"yes\"\n\n[[bond]]\nfrom = \"v\"\nto = \"wall.a\"\n")),
        ("contact_negative_stiffness", format!("{BASE}{}", "\n[[element]]\nname = \"wall\"\ntype = \"rotational_contact\"\nstiffness = -5.0\ngap = 0.6\ndamping = 1.0\n\n[[bond]]\nfrom = \"v\"\nto = \"wall.a\"\n")),
        ("friction_zero_smoothing", format!("{BASE}{}", "\n[[element]]\nname = \"fr\"\ntype = \"friction\"\nviscous = 0.005\ncoulomb = 0.01\nsmoothing = 0.0\n\n[[bond]]\nfrom = \"v\"\nto = \"fr\"\n")),
        ("half_sine_missing_duration", format!("{BASE}{}", "\n[[element]]\nname = \"push\"\ntype = \"se\"\nvalue = { kind = \"half_sine\", start = 3.0, amplitude = -0.3 }\n\n[[bond]]\nfrom = \"push\"\nto = \"v\"\n")),
        ("head_negative_mass", format!("{BASE}{}", "\n[[element]]\nname = \"head\"\ntype = \"head\"\nmass = -4.0\nneck_stiffness = 500.0\nneck_damping = 30.0\n")),
        ("causal_conflict", "[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"m1\"\ntype = \"mass\"\nmass = 1.0\n\n[[element]]\nname = \"m2\"\ntype = \"mass\"\nmass = 2.0\n\n[[bond]]\nfrom = \"v\"\nto = \"m1\"\n\n[[bond]]\nfrom = \"v\"\nto = \"m2\"\n\n[simulation]\nconstraints = \"refuse\"\n".to_owned()),
        ("expression_chained_comparison", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"if(0 < q < 1, q^2, q)\"\n")),
        ("expression_syntax", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*q^^2\"\n")),
        ("expression_unknown_function", format!("{BASE}{}", "\n[[element]]\nname = \"d\"\ntype = \"dissipator\"\ne = \"2*maxx(f, 0)\"\n")),
        ("expression_unknown_variable", format!("{}{BASE}{}", "[parameters]\nk = 2.0\n\n", "\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*k*x^2\"\n")),
        ("integrator_name", format!("{BASE}{}", "\n[simulation]\nintegrator = \"gaus2\"\n")),
        ("lone_cr_line_end", BASE.replace('\n', "\r")),
        ("link_quantity", format!("{BASE}{}", "\n[[element]]\nname = \"g\"\ntype = \"gain\"\ngain = 2.0\n\n[[link]]\nfrom = \"mass.flw\"\nto = \"g.input\"\n")),
        ("mass_not_positive", "[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"mass\"\ntype = \"mass\"\nmass = -2.0\n\n[[bond]]\nfrom = \"v\"\nto = \"mass\"\n".to_owned()),
        ("max_iterations_not_whole", format!("{BASE}{}", "\n[simulation]\nmax_iterations = 2.5\n")),
        ("missing_name", "[[element]]\ntype = \"1\"\n".to_owned()),
        ("misspelt_name", "[[element]]\nnam = \"v\"\ntype = \"1\"\n".to_owned()),
        ("misspelt_type", "[[element]]\nname = \"v\"\ntyp = \"1\"\n".to_owned()),
        ("bond_to_itself", "[[element]]\nname = \"m\"\ntype = \"mass\"\nmass = 1.0\n\n[[bond]]\nfrom = \"m\"\nto = \"m\"\n".to_owned()),
        ("port_reversed", "[[subsystem]]\nname = \"damping\"\n\n[[subsystem.element]]\nname = \"plant\"\ntype = \"port\"\nvariable = \"flow\"\n\n[[subsystem.element]]\nname = \"v\"\ntype = \"1\"\n\n[[subsystem.element]]\nname = \"d\"\ntype = \"damper\"\ndamping = 1.0\n\n[[subsystem.bond]]\nfrom = \"plant\"\nto = \"v\"\n\n[[subsystem.bond]]\nfrom = \"v\"\nto = \"d\"\n\n[[element]]\nname = \"w\"\ntype = \"1\"\n\n[[element]]\nname = \"mass\"\ntype = \"mass\"\nmass = 1.0\n\n[[element]]\nname = \"ctrl\"\ntype = \"subsystem\"\nof = \"damping\"\n\n[[bond]]\nfrom = \"w\"\nto = \"mass\"\n\n[[bond]]\nfrom = \"ctrl.plant\"\nto = \"w\"\n".to_owned()),
        ("lone_spring", "[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = 1.0\n\n[[bond]]\nfrom = \"v\"\nto = \"s\"\n".to_owned()),
        ("subsystem_defined_twice", format!("{BASE}{}", "\n[[subsystem]]\nname = \"cell\"\n\n[[subsystem.element]]\nname = \"v\"\ntype = \"1\"\n\n[[subsystem]]\nname = \"cell\"\n\n[[subsystem.element]]\nname = \"w\"\ntype = \"0\"\n")),
        ("nan_parameter", "[parameters]\nk = nan\n".to_owned()),
        ("number_in_quotes", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = \"80\"\n\n[[bond]]\nfrom = \"v\"\nto = \"s\"\n")),
        ("negative_damping", format!("{BASE}{}", "\n[[element]]\nname = \"d\"\ntype = \"damper\"\ndamping = -0.5\n\n[[bond]]\nfrom = \"v\"\nto = \"d\"\n")),
        ("port_twice", format!("{BASE}{}", "\n[[element]]\nname = \"w\"\ntype = \"1\"\n\n[[bond]]\nfrom = \"w\"\nto = \"mass\"\n")),
        ("port_unconnected", format!("{BASE}{}", "\n[[element]]\nname = \"spring\"\ntype = \"spring\"\nstiffness = 1.0\n")),
        ("profile_kind", format!("{BASE}{}", "\n[[element]]\nname = \"f\"\ntype = \"se\"\nvalue = { kind = \"setp\", after = 1.0 }\n\n[[bond]]\nfrom = \"f\"\nto = \"v\"\n")),
        ("tab_indented_expression", format!("{BASE}{}", "\n[[element]]\n\tname = \"s\"\n\ttype = \"storage\"\n\tkind = \"c\"\n\tH = \"0.5*q^^2\"\n")),
        ("requirement_not_met_by_the_defaults", format!("{}{BASE}", "[parameters]\nlo = 3.0\nhi = 2.0\n\n[[require]]\ncondition = \"lo < hi\"\nmessage = \"the range must not be empty\"\n\n")),
        ("requirement_of_an_unknown_parameter", format!("{}{BASE}", "[parameters]\nlo = 1.0\nhi = 2.0\n\n[[require]]\ncondition = \"lo < high\"\n\n")),
        ("requirement_without_condition", format!("{}{BASE}", "[parameters]\nlo = 1.0\n\n[[require]]\nmessage = \"lo > 0\"\n\n")),
        ("requirement_not_met_by_an_instance", "[[subsystem]]\nname = \"range\"\n\n[subsystem.parameters]\nlo = 1.0\nhi = 2.0\n\n[[subsystem.require]]\ncondition = \"lo < hi\"\n\n[[subsystem.element]]\nname = \"a\"\ntype = \"port\"\nvariable = \"flow\"\n\n[[subsystem.element]]\nname = \"w\"\ntype = \"1\"\n\n[[subsystem.element]]\nname = \"m\"\ntype = \"mass\"\nmass = \"hi - lo\"\n\n[[subsystem.bond]]\nfrom = \"a\"\nto = \"w\"\n\n[[subsystem.bond]]\nfrom = \"w\"\nto = \"m\"\n\n[[element]]\nname = \"r\"\ntype = \"subsystem\"\nof = \"range\"\nparams = { lo = 4.0 }\n\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstiffness = 1.0\n\n[[bond]]\nfrom = \"s\"\nto = \"r.a\"\n".to_owned()),
        ("toml_syntax", "name = \"x\n".to_owned()),
        ("two_sources", "[[element]]\nname = \"n\"\ntype = \"0\"\n\n[[element]]\nname = \"a\"\ntype = \"se\"\nvalue = 1.0\n\n[[element]]\nname = \"b\"\ntype = \"se\"\nvalue = 2.0\n\n[[element]]\nname = \"r\"\ntype = \"resistor\"\nresistance = 1.0\n\n[[bond]]\nfrom = \"a\"\nto = \"n\"\n\n[[bond]]\nfrom = \"b\"\nto = \"n\"\n\n[[bond]]\nfrom = \"n\"\nto = \"r\"\n".to_owned()),
        ("unicode_minus_in_expression", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"storage\"\nkind = \"c\"\nH = \"0.5*q^2 − θ·q\"\n")),
        ("unicode_minus_in_number", "[[element]]\nname = \"mass\"\ntype = \"mass\"\nmass = −2.0\n".to_owned()),
        ("unicode_name", format!("{BASE}{}", "\n[[bond]]\nfrom = \"v\"\nto = \"θmass\"\n")),
        ("unknown_field", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"spring\"\nstifness = 1.0\n")),
        ("unknown_parameter", "[parameters]\nmass = 1.0\n\n[[element]]\nname = \"m\"\ntype = \"mass\"\nmass = \"mas\"\n".to_owned()),
        ("unknown_top_key", "elements = []\n".to_owned()),
        ("unknown_type", format!("{BASE}{}", "\n[[element]]\nname = \"s\"\ntype = \"sprng\"\nstiffness = 1.0\n")),
    ]
}

fn render() -> String {
    let mut text = String::new();
    for (name, src) in cases() {
        let r = Model::from_toml(&src, "model.toml").and_then(|m| {
            m.simulation_options()?;
            m.compile().map(|_| ())
        });
        let msg = match r {
            Ok(()) => panic!("case {name} compiled without an error"),
            Err(d) => d.to_string(),
        };
        text.push_str(&format!("=== {name}\n{msg}\n\n"));
    }
    text
}

#[test]
fn every_mistake_has_a_located_message() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/model_errors.txt");
    let actual = render();
    if std::env::var_os("PHS_BLESS").is_some() {
        std::fs::write(&path, &actual).unwrap();
    }
    let expected = std::fs::read_to_string(&path).expect("golden file (run with PHS_BLESS=1 to create it)");
    for (a, e) in actual.split("\n=== ").zip(expected.split("\n=== ")) {
        assert_eq!(a, e, "a diagnostic changed; rerun with PHS_BLESS=1 if the change is intended");
    }
    assert_eq!(actual, expected);
}

#[test]
fn every_diagnostic_names_file_line_and_column() {
    for (name, src) in cases() {
        let d = Model::from_toml(&src, "model.toml")
            .and_then(|m| {
                m.simulation_options()?;
                m.compile().map(|_| ())
            })
            .unwrap_err();
        assert_eq!(d.file, "model.toml", "{name}");
        assert!(d.line >= 1 && d.column >= 1, "{name}");
        // lines end with \n, \r\n or a lone \r (str::lines knows only the first two)
        let line = src.split("\r\n").flat_map(|l| l.split(['\r', '\n'])).nth(d.line - 1).unwrap_or_default();
        assert_eq!(line, d.source_line, "{name}: the quoted line is the file's line {}", d.line);
    }
}

/// A tiny deterministic generator for the mutation test.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 as usize
    }
}

#[test]
fn the_parser_never_panics_on_mutated_files() {
    let files = ["mass_spring_damper.toml", "dc_motor.toml", "hardening_spring.toml", "energy_tank_a.toml"];
    let alphabet: Vec<char> = "[]{}=\"'.,#\n 0123456789abcdefxyz_-+*/^()eE".chars().collect();
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let mut errors = 0;
    for f in files {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models").join(f);
        let src: Vec<char> = std::fs::read_to_string(path).unwrap().chars().collect();
        for _ in 0..150 {
            let mut s = src.clone();
            for _ in 0..1 + rng.next() % 4 {
                let at = rng.next() % s.len().max(1);
                match rng.next() % 3 {
                    0 => {
                        let i = at.min(s.len() - 1);
                        s.remove(i);
                    }
                    1 => s.insert(at, alphabet[rng.next() % alphabet.len()]),
                    _ => {
                        let i = at.min(s.len() - 1);
                        s[i] = alphabet[rng.next() % alphabet.len()];
                    }
                }
            }
            let text: String = s.into_iter().collect();
            let r = Model::from_toml(&text, "mutated.toml").and_then(|m| {
                m.simulation_options()?;
                m.compile().map(|_| ())
            });
            if let Err(d) = r {
                errors += 1;
                let shown = d.to_string();
                assert!(shown.contains("mutated.toml:"), "{shown}");
            }
        }
    }
    assert!(errors > 100, "the mutations should break most files ({errors} did)");
}
