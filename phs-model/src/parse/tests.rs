#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::string_slice, clippy::panic)]
use super::*;

/// The whole file's reading, and the piecewise one (cut before every simple header), each
/// with the file's name and text set as `parse_in` sets them.
fn both(src: &str) -> (Result<Model, Diagnostic>, Option<Model>) {
    let src: Arc<str> = Arc::from(src);
    let ctx = Ctx { file: "m.toml", src: &src, base: 0 };
    let finish = |mut m: Model| {
        m.file = "m.toml".into();
        m.src = Arc::clone(&src);
        m
    };
    let whole = whole(&ctx, &mut Loader::default(), 0).map(finish);
    let starts = split::pieces(&src, 1);
    let pieces = in_pieces(&mut Loader::default(), &src, "m.toml", 0, &starts).map(finish);
    (whole, pieces)
}

/// A loader that cuts pieces of about `piece` bytes.
fn small(piece: usize) -> Loader {
    Loader { piece, ..Loader::default() }
}

/// Every model file in the repository (examples, the book, the tests' fixtures).
fn model_files() -> Vec<(PathBuf, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    let mut dirs: Vec<PathBuf> =
        ["examples", "book/src", "tests", "phs-cli/tests", "phs-draw/tests"].iter().map(|d| root.join(d)).collect();
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "toml")
                && let Ok(text) = std::fs::read_to_string(&p)
            {
                files.push((p, text));
            }
        }
    }
    assert!(files.len() > 20, "found {} model files", files.len());
    files
}

#[test]
fn pieces_read_every_model_file_as_the_whole_does() {
    let mut read = 0;
    for (path, text) in model_files() {
        match both(&text) {
            (Ok(whole), Some(pieces)) => {
                assert_eq!(whole, pieces, "{}", path.display());
                read += 1;
            }
            // inline subsystems and includes are read relative to `m.toml`: either way
            (Err(_), None) => {}
            (Ok(_), None) if split::pieces(&text, 1).len() <= 2 => {}
            (Ok(_), None) => panic!("{}: valid, and its pieces did not read", path.display()),
            (Err(e), Some(_)) => panic!("{}: pieces read a file the whole rejects: {e:?}", path.display()),
        }
    }
    assert!(read > 10, "{read} files read in pieces");
}

/// Files whose pieces each parse but do not combine: the reading falls back to the whole
/// file, with its answer and its error.
#[test]
fn pieces_that_do_not_combine_fall_back_to_the_whole_file() {
    let el = |n: &str| format!("[[element]]\nname = \"{n}\"\ntype = \"mass\"\nmass = 1.0\n");
    let cases = [
        // a table defined twice, far apart
        format!("[simulation]\ndt = 0.1\n{}[simulation]\nt_end = 1.0\n", el("a")),
        // an inline array, then array tables of the same key
        format!("element = [{{ name = \"a\", type = \"mass\", mass = 1.0 }}]\n{}", el("b")),
        // a top-level key, then a table of that name
        format!("name = \"x\"\n{}[name]\nx = 1\n", el("a")),
        // a table, then a later dotted header extending it: valid TOML
        format!("[simulation]\ndt = 0.1\n{}[simulation.more]\nx = 1\n", el("a")),
        // array tables interleaved with another key, and a sub-table of the last element
        format!("{}{}[element.extra]\nx = 1\n{}", el("a"), "[[bond]]\nfrom = \"a\"\nto = \"b\"\n", el("b")),
        // a later piece that is not valid on its own
        format!("{}[[element]]\nname = \"b\"\ntype = \n", el("a")),
    ];
    for text in cases {
        let (whole, pieces) = both(&text);
        if let Some(p) = &pieces {
            assert_eq!(whole.as_ref().ok(), Some(p), "{text}");
        }
        let read = parse_in(&mut small(1), Arc::from(text.as_str()), "m.toml", 0);
        assert_eq!(read, whole, "{text}");
    }
}

#[test]
fn a_large_generated_file_reads_in_pieces_as_a_whole() {
    let mut text = String::from("name = \"chain\"\n[parameters]\nk = 2.0\n");
    for i in 0..300 {
        text.push_str(&format!("[[element]]\nname = \"m{i}\"\ntype = \"mass\"\nmass = 1.0 # [[element]]\n"));
        text.push_str(&format!("[[element]]\nname = \"s{i}\"\ntype = \"spring\"\nstiffness = \"k\"\n"));
        text.push_str(&format!("[[bond]]\nfrom = \"m{i}\"\nto = \"s{i}\"\n"));
    }
    text.push_str("[simulation]\ndt = 0.001\nt_end = 1.0\n");
    let (whole, pieces) = both(&text);
    let whole = whole.expect("valid");
    assert_eq!(whole.elements.len(), 600);
    assert_eq!(Some(&whole), pieces.as_ref());
    // a byte-order mark before the first header
    let after = text.find("[[element]]").unwrap();
    let (with_bom, pieces) = both(&format!("\u{feff}{}", &text[after..]));
    assert!(with_bom.is_ok() && with_bom.ok() == pieces, "the pieces of a file with a byte-order mark");
    // and through the reader, with pieces of a few elements
    let read = parse_in(&mut small(256), Arc::from(text.as_str()), "m.toml", 0).expect("valid");
    assert_eq!(read.bonds, whole.bonds);
    assert_eq!(read.elements, whole.elements);
}

/// Lines of TOML, valid and not, that interact across pieces: repeated and extended
/// tables, inline arrays against array tables, header-like text in strings and comments,
/// unclosed values.
const BLOCKS: [&str; 18] = [
    "[[element]]\nname = \"a\"\ntype = \"mass\"\nmass = 1.0\n",
    "[[element]]\nname = \"b\"\ntype = \"spring\"\nstiffness = 2.0\n",
    "[[element]]\nname = \"c\"\ntype = \"1\"\n",
    "[[bond]]\nfrom = \"c\"\nto = \"a\"\n",
    "[[link]]\nfrom = \"a.state\"\nto = \"b.x\"\n",
    "[simulation]\ndt = 0.01\n",
    "[simulation.more]\nx = 1\n",
    "[parameters]\nk = 1.0\n",
    "[element.extra]\nx = 1\n",
    "[[element.profile]]\nt = 1\n",
    "name = \"top\"\n",
    "element = [{ name = \"i\", type = \"1\" }]\n",
    "doc = \"\"\"\n[[element]]\nname = \"s\"\n\"\"\"\n",
    "# [[element]]\n",
    "x = [\n[1],\n[2]]\n",
    "y = [\n",
    "[ \"quoted\" ]\nz = 1\n",
    "[[subsystem]]\nname = \"p\"\n[[subsystem.element]]\nname = \"q\"\ntype = \"1\"\n",
];

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config {
        cases: phs_testkit::random::property_cases(256),
        rng_seed: proptest::test_runner::RngSeed::Fixed(phs_testkit::random::property_seed()),
        ..proptest::test_runner::Config::default()
    })]
    /// However blocks combine, reading in pieces gives what reading the whole gives: the
    /// same model, or the same error; and the pieces never read a file the whole rejects.
    #[test]
    fn pieces_and_the_whole_agree(blocks in proptest::collection::vec(0..BLOCKS.len(), 0..12)) {
        let text: String = blocks.iter().map(|&b| BLOCKS[b]).collect();
        let (whole, pieces) = both(&text);
        if let Some(p) = &pieces {
            proptest::prop_assert_eq!(whole.as_ref().ok(), Some(p));
        }
        let read = parse_in(&mut small(1), Arc::from(text.as_str()), "m.toml", 0);
        proptest::prop_assert_eq!(read, whole);
    }
}

/// A failing subsystem file below large files (each read in pieces, then again as a whole
/// because what it includes fails) is parsed once per including file, not twice per level.
#[test]
fn a_failing_include_below_large_files_is_parsed_once() {
    let dir = std::env::temp_dir().join(format!("phs-pieces-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let levels = 8;
    let padding: String =
        (0..40).map(|i| format!("[[element]]\nname = \"m{i}\"\ntype = \"mass\"\nmass = 1.0\n")).collect();
    for i in 0..levels {
        let text = format!("{padding}[[subsystem]]\nname = \"s\"\nfile = \"a{}.toml\"\n", i + 1);
        std::fs::write(dir.join(format!("a{i}.toml")), text).unwrap();
    }
    std::fs::write(dir.join(format!("a{levels}.toml")), "[[element]]\nname = \"x\"\ntype = \n").unwrap();
    let mut loader = small(256);
    let path = dir.join("a0.toml");
    let src: Arc<str> = Arc::from(std::fs::read_to_string(&path).unwrap());
    let read = parse_in(&mut loader, src, &path.display().to_string(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
    let e = read.unwrap_err();
    assert!(e.file.ends_with(&format!("a{levels}.toml")), "{e:?}");
    assert!(loader.parses <= 2 * (levels + 1), "{} parses for {levels} levels", loader.parses);
}

#[test]
fn a_duplicate_names_where_the_first_one_is() {
    let read = |text: &str| parse(text, "m.toml").unwrap_err();
    let d = read("name = \"x\"\n[simulation]\ndt = 0.1\n[[element]]\nname = \"v\"\ntype = \"1\"\n[simulation]\n");
    assert_eq!((d.line, d.column), (7, 2));
    assert!(d.help.as_deref().unwrap().contains("[simulation] is already defined at line 2"), "{d}");
    let d = read("[[element]]\nname = \"v\"\ntype = \"1\"\nname = \"w\"\n");
    assert!(d.help.as_deref().unwrap().contains("`name` is already set at line 2"), "{d}");
    // the same key in another table is not the one
    let d = read("[parameters]\nk = 1\n[simulation]\ndt = 1\n[parameters]\nk = 2\n");
    assert!(d.help.as_deref().unwrap().contains("[parameters] is already defined at line 1"), "{d}");
    let d = read("x = 1\n\"x\" = 2\n");
    assert!(d.help.as_deref().unwrap().starts_with("a key is set once"), "{d}");
}
