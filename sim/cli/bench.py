"""``fxshade bench``: evaluations per second of the model, np.power and fxpmath."""

from fxshade.model.datapath import default_threads

from fxshade.sim.reports.bench import DISTRIBUTION_WORDS, DISTRIBUTIONS, run_bench
from fxshade.sim.cli.options import add_config_arguments, config_from_args
from fxshade.sim.progress import progress_bar

HELP = "measure evaluations/s of the bit-accurate model, float np.power and fxpmath"


def add_arguments(parser):
    parser.add_argument("--count", type=int, default=1 << 22,
                        help="inputs, the same for every contender (default 4194304)")
    parser.add_argument("--fxp-count", type=int,
                        help="how many of them the slow fxpmath twin runs (default all)")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many (default 3)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the random inputs (default 0)")
    parser.add_argument("--distribution", choices=list(DISTRIBUTIONS), action="append",
                        help="input distribution; repeat for several (default: both)")
    add_config_arguments(parser)


def run(args):
    config = config_from_args(args)
    distributions = args.distribution or list(DISTRIBUTIONS)
    results = []
    with progress_bar(4 * len(distributions), "fxshade bench", unit="timing") as bar:
        for distribution in distributions:
            bar.set_postfix_str(distribution)
            results.append(run_bench(config, count=args.count, seed=args.seed,
                                     repeat=args.repeat, fxp_count=args.fxp_count,
                                     distribution=distribution,
                                     step=lambda done, total: bar.update()))
    for distribution, result in zip(distributions, results):
        fxp = "" if args.fxp_count is None or args.fxp_count >= result.count else \
            f" on the first {args.fxp_count:,} inputs"
        print(f"{result.count:,} inputs, {distribution}: {DISTRIBUTION_WORDS[distribution]}")
        print(f"  best of {args.repeat} runs each (fxpmath: one run{fxp})")
        names = {"model": "model, 1 thread",
                 "model-threads": f"model, {default_threads()} threads",
                 "np.power": "float np.power(c, n)", "fxpmath": "fxpmath twin"}
        for key, label in names.items():
            print(f"  {label:<22} {result.rates[key] / 1e6:9.2f} M evaluations/s")
        print(f"  model / np.power       {result.ratio('model', 'np.power'):9.2f}x "
              f"(threads: {result.ratio('model-threads', 'np.power'):.2f}x)")
        print(f"  model / fxpmath        {result.ratio('model', 'fxpmath'):9.1f}x "
              f"(threads: {result.ratio('model-threads', 'fxpmath'):.1f}x)")
    return 0
