//! The subcommands, one module each. Each module exports `ABOUT` (the one-line help), `Args`
//! (its clap arguments) and `execute(Args) -> CliResult`. To add a subcommand, add one line
//! `Variant => module,` to the list below.

macro_rules! commands {
    ($($variant:ident => $module:ident,)*) => {
        $(pub mod $module;)*

        /// The subcommands.
        #[derive(clap::Subcommand)]
        pub enum Command {
            $(
                #[command(about = $module::ABOUT)]
                $variant($module::Args),
            )*
        }

        impl Command {
            /// Runs the subcommand.
            pub fn execute(self) -> crate::diag::CliResult {
                match self {
                    $(Command::$variant(args) => $module::execute(args),)*
                }
            }
        }
    };
}

commands! {
    Run => run,
    Sweep => sweep,
    Linearize => linearize,
    Vehicles => vehicles,
    Ident => ident,
    Diagnose => diagnose,
    Log => log,
}
