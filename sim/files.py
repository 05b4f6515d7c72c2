"""How the commands write their outputs: whole files or nothing, with the user's permissions.

Every ``fxshade`` command that writes files (``verilog``, ``vectors``, ``design``, ``report``,
``compare``) follows the same rules, and follows them through this module:

- **Missing folders are created.** An output path whose folders do not exist yet gets them,
  as ``mkdir -p`` would. Folders created by a run that fails or is interrupted are removed
  again if they are still empty. Before any long computation, a command checks that the
  output can be created: that no file stands where a folder must be, that the nearest
  existing folder is writable (:func:`check_output_file`, :func:`check_output_folder`).
- **Whole files or nothing.** Each file is written as a temporary ``.fxshade-*.tmp`` file in
  the target's own folder (so that the final rename never crosses file systems) and renamed
  over the target only when it is complete. On an error, Ctrl-C or SIGTERM (which the CLI
  turns into :exc:`KeyboardInterrupt`), the temporary files are removed.
- **The umask decides the permissions**, as for any file that ``open`` creates: the
  temporary file (which :func:`tempfile.mkstemp` makes ``0o600``) is set to
  ``0o666 & ~umask`` before the rename.
- **A path that names a folder is not a file.** An output file path that is an existing
  folder (``-o .``) is refused with a message that names the flag.
- **No command overwrites its own inputs.** :func:`check_not_inputs` compares the resolved
  paths of everything a command will write with its input files (``--config``,
  ``--model-config``, ...) and refuses an overlap.

Errors name the user's path and the flag that gave it, never the temporary file: bad paths
raise :exc:`ValueError` (exit status 2 of the CLI), a failed write (a full disk) raises
:exc:`~fxshade.model.errors.FxshadeError` (exit status 1).
"""

import contextlib
import os
import tempfile

from fxshade.model.errors import FxshadeError

__all__ = ["TEMP_PREFIX", "TEMP_SUFFIX", "check_output_file", "check_output_folder",
           "check_not_inputs", "make_folders", "atomic_files", "atomic_write", "file_mode"]

#: Temporary files are named ``.fxshade-XXXXXXXX.tmp``, in the folder of their target.
TEMP_PREFIX = ".fxshade-"
TEMP_SUFFIX = ".tmp"


def file_mode():
    """``0o666 & ~umask``: the permissions that ``open(path, "w")`` would give a new file."""
    # The umask can only be read by setting it; set it straight back.
    umask = os.umask(0o022)
    os.umask(umask)
    return 0o666 & ~umask


def _nearest_existing(folder):
    while not os.path.exists(folder):
        parent = os.path.dirname(folder)
        if parent == folder:
            break
        folder = parent
    return folder


def _check_folder_can_exist(folder, path, flag):
    """Raise ValueError unless ``folder`` is, or can be made, a writable folder."""
    existing = _nearest_existing(folder)
    if not os.path.isdir(existing):
        raise ValueError(f"{flag}: cannot create the folder of {path!r}: {existing!r} is a "
                         f"file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{flag}: cannot write into {existing!r} (no permission), so not "
                         f"{path!r}")


def check_output_file(path, flag="--output"):
    """Check, before any work, that the file ``path`` can be written; return it absolute.

    Missing folders on the way are allowed (they are created when the file is written).

    Raises
    ------
    ValueError
        If ``path`` is empty or an existing folder, if a file stands where one of its folders
        must be, or if the nearest existing folder is not writable. The message names
        ``flag`` and ``path``.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError(f"{flag} must name a file, not an empty path")
    if os.path.isdir(path):
        raise ValueError(f"{flag} must name a file, not the folder {path!r}")
    absolute = os.path.abspath(path)
    _check_folder_can_exist(os.path.dirname(absolute), path, flag)
    return absolute


def check_output_folder(path, flag="--output"):
    """Check, before any work, that files can be written into the folder ``path`` (existing
    or to be created); return it absolute.

    Raises
    ------
    ValueError
        If ``path`` is empty or an existing file, or if the folder cannot be created or
        written. The message names ``flag`` and ``path``.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError(f"{flag} must name a folder, not an empty path")
    absolute = os.path.abspath(path)
    if os.path.exists(absolute) and not os.path.isdir(absolute):
        raise ValueError(f"{flag} must name a folder; {path!r} is a file")
    _check_folder_can_exist(absolute, path, flag)
    return absolute


def _same_file(a, b):
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_not_inputs(outputs, inputs):
    """Refuse to write over an input: each output path against each input path, resolved
    (symbolic links, ``..``, hard links of existing files).

    Parameters
    ----------
    outputs : iterable of (str, path-like)
        ``(flag, path)`` of every file the command will write; ``flag`` says where the path
        came from (``"--output"``, ``"the sidecar of --output"``).
    inputs : iterable of (str, path-like or None)
        ``(flag, path)`` of the input files; ``None`` paths (flags not given) are skipped.

    Raises
    ------
    ValueError
        Naming both flags and the path.
    """
    inputs = [(flag, os.fspath(path)) for flag, path in inputs if path is not None]
    for out_flag, out_path in outputs:
        out_path = os.fspath(out_path)
        for in_flag, in_path in inputs:
            if _same_file(out_path, in_path):
                raise ValueError(f"{out_flag} would write {out_path!r} over the input file "
                                 f"{in_path!r} of {in_flag}; choose another output path")


@contextlib.contextmanager
def make_folders(folder):
    """Create ``folder`` and its missing parents for the block; if the block fails (an
    exception, Ctrl-C), remove again those that this call created and that are still empty.

    Yields the absolute folder.
    """
    folder = os.path.abspath(os.fspath(folder))
    created = []
    probe = folder
    while not os.path.exists(probe):
        created.append(probe)
        parent = os.path.dirname(probe)
        if parent == probe:
            break
        probe = parent
    os.makedirs(folder, exist_ok=True)
    try:
        yield folder
    except BaseException:
        for made in created:  # deepest first
            try:
                os.rmdir(made)
            except OSError:
                break  # not empty (or gone): its parents are not empty either
        raise


def _write_error(error, path, flag):
    reason = error.strerror or str(error)
    return FxshadeError(f"{flag}: cannot write {path!r}: {reason}")


@contextlib.contextmanager
def atomic_files(paths, *, flag="--output", binary=False, encoding="ascii"):
    """Files that appear under ``paths`` only if the block completes.

    Each is written as a temporary file in its target's folder (missing folders are made),
    set to the umask's permissions and renamed over the target at the end. If the block
    raises (or is interrupted), the temporary files and the folders made for them (if empty)
    are removed and no target changes.

    Parameters
    ----------
    paths : sequence of path-like
    flag : str
        The option that named the paths, for error messages.
    binary : bool
        Yield files opened in ``"wb"`` mode; by default text with ``\\n`` line ends.
    encoding : str
        Of text files (default ASCII: generated Verilog and vectors are plain ASCII).

    Yields
    ------
    list of file objects, in the order of ``paths``.

    Raises
    ------
    ValueError
        If a path is an existing folder or its folder cannot be made (see
        :func:`check_output_file`).
    FxshadeError
        If the system refuses a write (a full disk, permissions): names the target path.
    """
    paths = [os.fspath(path) for path in paths]
    for path in paths:
        check_output_file(path, flag)
    mode = file_mode()
    temporaries, files = [], []
    with contextlib.ExitStack() as folders:
        try:
            for path in paths:
                folder = folders.enter_context(make_folders(os.path.dirname(
                    os.path.abspath(path))))
                try:
                    handle, temporary = tempfile.mkstemp(dir=folder, prefix=TEMP_PREFIX,
                                                         suffix=TEMP_SUFFIX)
                except OSError as error:
                    raise _write_error(error, path, flag) from error
                temporaries.append(temporary)
                if binary:
                    files.append(os.fdopen(handle, "wb"))
                else:
                    files.append(os.fdopen(handle, "w", encoding=encoding, newline="\n"))
            target = paths[0] if len(paths) == 1 else ", ".join(paths)
            try:
                yield files
                for file in files:
                    file.close()
                for temporary, path in zip(temporaries, paths):
                    target = path
                    os.chmod(temporary, mode)
                    os.replace(temporary, path)
            except OSError as error:
                raise _write_error(error, target, flag) from error
            temporaries = []
        finally:
            for file in files:
                try:
                    file.close()
                except OSError:
                    pass
            for temporary in temporaries:
                try:
                    os.unlink(temporary)
                except FileNotFoundError:
                    pass


def atomic_write(path, write, *, flag="--output", binary=False, encoding="ascii"):
    """Write one file through :func:`atomic_files`; ``write(file)`` fills it."""
    with atomic_files([path], flag=flag, binary=binary, encoding=encoding) as (file,):
        write(file)
