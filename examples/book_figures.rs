//! Every figure and generated table of the book, from real runs.
//!
//! ```text
//! cargo run --release --example book_figures -- book/src
//! ```
//!
//! Writes SVG figures into `DIR/figures/` and Markdown tables and command transcripts into
//! `DIR/generated/` (`DIR` is the one argument; nothing is written to the working directory).
//! The book includes these files; `tests/it/book.rs` regenerates them into a temporary directory,
//! compares them with the committed ones and checks the claims the text makes about them
//! (`phs_book::Claims`). The generator is the crate `phs-book`.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args_os().skip(1);
    let (Some(dir), None) = (args.next(), args.next()) else {
        eprintln!("usage: book_figures DIR   (for the book: book_figures book/src)");
        std::process::exit(2);
    };
    let claims = phs_book::generate(Path::new(&dir))?;
    println!("wrote the book's figures and tables into {}", Path::new(&dir).display());
    println!("{claims:#?}");
    Ok(())
}
