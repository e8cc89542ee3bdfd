use super::*;

fn one() -> Element {
    Element::new(ElementKind::Junction(JunctionKind::One), "1")
}

/// The name table keeps finding every name and refusing every repeat while it grows past
/// its reserved size (each growth rehashes from the stored hashes, not the names).
#[test]
fn names_resolve_and_repeat_after_growing_past_capacity() {
    let mut g = BondGraph::with_capacity(4, 0);
    let ids: Vec<ElementId> = (0..5000).map(|i| g.add(&format!("n{i}"), one()).unwrap()).collect();
    for (i, &id) in ids.iter().enumerate() {
        assert_eq!(g.id(&format!("n{i}")), Some(id));
        let again = g.add(&format!("n{i}"), one());
        assert!(matches!(again, Err(PhsError::DuplicateName { ref name }) if *name == format!("n{i}")));
    }
    assert_eq!(g.id("n5000"), None);
    assert_eq!(g.id("n"), None);
    assert_eq!(g.len(), 5000);
    // a clone has its own table over its own nodes
    let mut c = g.clone();
    c.add("extra", one()).unwrap();
    assert!(c.id("extra").is_some() && g.id("extra").is_none());
}

/// `add_all` adds in order and checks every name as `add` does; an invalid or repeated
/// name (against the graph or earlier in the batch) leaves the graph as it was, and the
/// graph then goes on handing out the same ids.
#[test]
fn add_all_is_add_in_order_or_nothing() {
    let mut g = BondGraph::new();
    let a = g.add("a", one()).unwrap();
    let ids = g.add_all((0..2000).map(|i| (format!("n{i}"), one()))).unwrap();
    assert_eq!(ids.len(), 2000);
    for (i, &id) in ids.iter().enumerate() {
        assert_eq!(g.id(&format!("n{i}")), Some(id));
        assert_eq!(g.name(id), Some(format!("n{i}").as_str()));
    }
    assert!(ids.windows(2).all(|w| w[0] < w[1]) && a < ids[0]);
    let before: Vec<String> = g.elements().map(|(_, n, _)| n.to_owned()).collect();
    let failures: [(Vec<&str>, &str); 4] = [
        (vec!["x", "y", "a"], "a"),     // repeats an element already there
        (vec!["x", "y", "x"], "x"),     // repeats an earlier one of the batch
        (vec!["x", "y z", "w"], "y z"), // not a name
        (vec!["x", "n1999", "n1999"], "n1999"),
    ];
    for (batch, culprit) in failures {
        let e = g.add_all(batch.iter().map(|&n| (n, one()))).unwrap_err();
        let named = match &e {
            PhsError::DuplicateName { name } | PhsError::InvalidName { name, .. } => name.as_str(),
            other => panic!("{other:?}"),
        };
        assert_eq!(named, culprit);
        let now: Vec<String> = g.elements().map(|(_, n, _)| n.to_owned()).collect();
        assert_eq!(now, before);
        assert_eq!((g.id("x"), g.id("y")), (None, None));
    }
    // nothing was left behind: the same ids again, in order, and every name still resolves
    let more = g.add_all(["x", "y"].map(|n| (n, one()))).unwrap();
    let single = g.add("z", one()).unwrap();
    assert!(ids[1999] < more[0] && more[0] < more[1] && more[1] < single);
    assert_eq!(g.add("x", one()).unwrap_err().to_string(), PhsError::DuplicateName { name: "x".into() }.to_string());
    assert_eq!(g.id("n7"), Some(ids[7]));
    assert_eq!(g.len(), 2004);
    assert_eq!(g.add_all(Vec::<(String, Element)>::new()).unwrap(), vec![]);
}
