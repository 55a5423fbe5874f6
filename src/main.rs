//! The `touchdown` command line.

fn main() {
    std::process::exit(touchdown::cli::main());
}
