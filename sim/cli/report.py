"""``fxshade report``: the offline HTML report with its data and plots."""

import os

from fxshade.sim.cli.options import add_config_arguments, check_jobs, config_from_args
from fxshade.sim.files import check_not_inputs, check_output_folder

HELP = ("write an offline HTML report (error, energy, error against bit width, rendered "
        "highlights) with its CSV/JSON data and PNG plots")


def add_arguments(parser):
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="folder to write into (missing folders are created)")
    parser.add_argument("--quick", action="store_true",
                        help="a reduced sweep and fewer exponents (measured: 12 to 16 s on "
                             "two cores)")
    parser.add_argument("--grid", action="store_true",
                        help="sweep every combination of the widths, not two axes (the full "
                             "grid is 782 points: many minutes)")
    parser.add_argument("--jobs", type=int, metavar="N",
                        help="worker processes of the sweep (default: the machine's cores)")
    parser.add_argument("--no-progress", action="store_true",
                        help="show no progress on stderr (by default a bar on a terminal, a "
                             "start and an end line otherwise)")
    add_config_arguments(parser)


def run(args):
    from fxshade.sim.reports.report import ReportPlan, build_report, output_files
    config = config_from_args(args)
    check_jobs(args.jobs)
    plan = ReportPlan(quick=args.quick, grid=args.grid)
    check_output_folder(args.output, "--output")
    check_not_inputs([("--output", path) for path in output_files(args.output, plan)],
                     [("--config", args.config)])
    build_report(args.output, plan=plan, config=config,
                 progress=not args.no_progress, jobs=args.jobs)
    print(os.path.join(args.output, "report.html"))
    return 0
