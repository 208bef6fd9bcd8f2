"""vic's errors: one base class that carries the exit code vic-run ends with.

    VicError            exit 1
      InputError        exit 2: bad input (a scenario, demonstrations, a schedule, a log,
                        tolerances, a URDF, an option or a file that cannot be used)
      RunError          exit 1: a run, a build or the FMU failed
      Regression        exit 1: a comparison found signals outside their tolerances
      Interrupted       exit 128 + the signal's number: SIGINT 130, SIGTERM 143, SIGHUP 129
                        stopped the run (vic.stop); its log holds the steps that ran

Each message names the file, the field and what was expected. A bug raises something
else, and vic-run shows its traceback.
"""


class VicError(Exception):
    exit_code = 1


class InputError(VicError):
    exit_code = 2


class RunError(VicError):
    exit_code = 1


class Regression(VicError):
    exit_code = 1


class Interrupted(VicError):
    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.exit_code = 128 + signum
