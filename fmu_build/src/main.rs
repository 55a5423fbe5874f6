fn main() {
    println!("packager: not yet");
}
