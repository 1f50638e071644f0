"""docker/Dockerfile, docker/compose.yaml and .dockerignore, checked without a container engine.

The Dockerfile is read into instructions by a small parser (comments, continuation lines,
exec-form JSON); ENTRYPOINT + CMD, and every compose service's command after the
`${VAR:-default}` substitution compose performs, must be accepted by `sitl`'s own argument
parser (`fleet.cli.build_parser()`, what `sitl` runs), and the endpoints must agree: the stack,
the monitor and the recorder join the router where zenohd listens, on loopback. Running those
commands for real: tests/integration/test_docker_commands.py.
"""

from __future__ import annotations

import importlib.metadata
import json
import re
import shlex
import tomllib
from dataclasses import dataclass
from pathlib import PurePosixPath, Path

import pytest
import yaml

from fleet.cli import build_parser
from fleet.commands.up import stack_config
from fleet.zenoh_router import parse_tcp_endpoint

REPO = Path(__file__).resolve().parents[2]
DOCKERFILE = REPO / "docker" / "Dockerfile"
COMPOSE = REPO / "docker" / "compose.yaml"
DOCKERIGNORE = REPO / ".dockerignore"
PYPROJECT = tomllib.loads((REPO / "pyproject.toml").read_text())

KNOWN_INSTRUCTIONS = {"FROM", "RUN", "COPY", "ENV", "WORKDIR", "USER", "ENTRYPOINT", "CMD", "ARG",
                      "LABEL", "EXPOSE"}
LOOPBACK = "127.0.0.1"
SITL_SERVICES = {"stack": "up", "monitor": "monitor", "recorder": "record"}  # service -> subcommand


# ---- Dockerfile ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Instruction:
    keyword: str    # upper case: FROM, RUN, COPY ...
    arguments: str  # the rest, continuation lines joined with one space
    line: int       # 1-based line of the keyword


def parse_dockerfile(text: str) -> list[Instruction]:
    """Instructions of a Dockerfile: `#` comment lines and blank lines skipped (inside a
    continued instruction too, as Docker does), a trailing backslash continues the line."""
    instructions: list[Instruction] = []
    pending: str | None = None
    start = 0
    for number, raw in enumerate(text.splitlines(), 1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        if pending is None:
            pending, start = "", number
        if stripped.endswith("\\"):
            pending += stripped[:-1].rstrip() + " "
            continue
        keyword, _, arguments = (pending + stripped).partition(" ")
        instructions.append(Instruction(keyword.upper(), arguments.strip(), start))
        pending = None
    if pending is not None:
        raise ValueError(f"{DOCKERFILE.name} line {start}: a continuation runs past the end of the file")
    return instructions


def exec_form(instruction: Instruction) -> list[str]:
    """The JSON array of an exec-form ENTRYPOINT / CMD (shell form runs under /bin/sh -c,
    which as PID 1 would not pass SIGTERM on to `sitl`)."""
    try:
        value = json.loads(instruction.arguments)
    except json.JSONDecodeError as exc:
        raise AssertionError(f"line {instruction.line}: {instruction.keyword} is not exec form "
                             f"(a JSON array): {exc}") from None
    assert isinstance(value, list) and all(isinstance(v, str) for v in value), (
        f"line {instruction.line}: {instruction.keyword} {value!r} is not a list of strings")
    return value


def env_assignments(instruction: Instruction) -> dict[str, str]:
    pairs = {}
    for word in shlex.split(instruction.arguments):
        name, sep, value = word.partition("=")
        assert sep, f"line {instruction.line}: ENV {word!r} is not NAME=VALUE"
        pairs[name] = value
    return pairs


def only(instructions: list[Instruction], keyword: str) -> Instruction:
    found = [i for i in instructions if i.keyword == keyword]
    assert len(found) == 1, f"{len(found)} {keyword} instructions, expected 1: {found}"
    return found[0]


@pytest.fixture(scope="module")
def dockerfile() -> list[Instruction]:
    return parse_dockerfile(DOCKERFILE.read_text())


def parse_sitl(argv: list[str]):
    """`sitl argv...` through sitl's own parser; an AssertionError naming argv when refused."""
    try:
        return build_parser().parse_args(argv)
    except SystemExit as exc:
        raise AssertionError(f"`sitl {' '.join(argv)}` refused by sitl's parser (exit {exc.code})") from None


def test_parser_joins_continuations_and_skips_comments():
    text = "# top\nFROM base:1\n\nRUN a \\\n    # inside\n    b \\\n    c\ncmd [\"x\"]\n"
    parsed = parse_dockerfile(text)
    assert parsed == [Instruction("FROM", "base:1", 2), Instruction("RUN", "a b c", 4),
                      Instruction("CMD", '["x"]', 8)], parsed
    with pytest.raises(ValueError, match="line 1"):
        parse_dockerfile("RUN a \\\n")


def test_dockerfile_uses_known_instructions_from_the_base_image(dockerfile):
    unknown = [(i.line, i.keyword) for i in dockerfile if i.keyword not in KNOWN_INSTRUCTIONS]
    assert not unknown, f"unknown instructions (line, keyword): {unknown}"
    assert dockerfile[0].keyword == "FROM", f"first instruction {dockerfile[0]}"
    only(dockerfile, "FROM")


def test_base_image_python_meets_requires_python(dockerfile):
    image = only(dockerfile, "FROM").arguments
    match = re.fullmatch(r"python:(\d+)\.(\d+)-slim", image)
    assert match, f"base image {image!r}, expected python:X.Y-slim"
    required = re.fullmatch(r">=(\d+)\.(\d+)", PYPROJECT["project"]["requires-python"])
    assert required, PYPROJECT["project"]["requires-python"]
    base, minimum = tuple(map(int, match.groups())), tuple(map(int, required.groups()))
    assert base >= minimum, f"image Python {base} below requires-python {minimum}"


def resolve(path: str, workdir: PurePosixPath) -> PurePosixPath:
    return PurePosixPath(path) if path.startswith("/") else workdir / path


def test_pip_installs_the_project_copied_from_the_context(dockerfile):
    """COPY . DEST (the context: the repository root, whose pyproject.toml is mavsitl's), then
    `pip install --no-cache-dir DEST` from the same directory."""
    workdir, copied_to, installed = PurePosixPath("/"), None, None
    for instruction in dockerfile:
        if instruction.keyword == "WORKDIR":
            workdir = resolve(instruction.arguments, workdir)
        elif instruction.keyword == "COPY":
            words = instruction.arguments.split()
            if words[:-1] == ["."]:
                copied_to = resolve(words[-1], workdir)
        elif instruction.keyword == "RUN" and "pip install" in instruction.arguments:
            words = shlex.split(instruction.arguments)
            at = words.index("install")
            assert "--no-cache-dir" in words, f"line {instruction.line}: pip install without --no-cache-dir"
            targets = [w for w in words[at + 1:] if not w.startswith("-")]
            assert len(targets) == 1, f"line {instruction.line}: pip install targets {targets}"
            installed = resolve(targets[0], workdir)
    assert copied_to is not None, "no `COPY . DEST` of the build context"
    assert installed == copied_to, f"pip installs {installed}, the project is copied to {copied_to}"
    assert PYPROJECT["project"]["name"] == "mavsitl", PYPROJECT["project"]["name"]


def test_entrypoint_is_the_sitl_console_script(dockerfile):
    entrypoint = exec_form(only(dockerfile, "ENTRYPOINT"))
    scripts = PYPROJECT["project"]["scripts"]
    assert entrypoint == ["sitl"], f"ENTRYPOINT {entrypoint}"
    assert scripts.get("sitl") == "fleet.cli:main", f"[project.scripts] {scripts}"


def test_entrypoint_and_cmd_are_a_valid_loopback_sitl_up(dockerfile):
    argv = exec_form(only(dockerfile, "ENTRYPOINT"))[1:] + exec_form(only(dockerfile, "CMD"))
    args = parse_sitl(argv)
    assert args.command == "up", f"CMD runs `sitl {args.command}`"
    assert args.zenoh_connect is None, f"CMD joins {args.zenoh_connect}; the image alone embeds its router"
    host, port = parse_tcp_endpoint(args.zenoh_listen)
    assert host == LOOPBACK, f"embedded router listens on {args.zenoh_listen}, not loopback"
    stack_config(args, args.vehicles, args.zenoh_listen).validate()   # vehicles, speed, ports
    assert (args.vehicles, args.speed, args.port_offset, port) == (1, 1.0, 0, 7447), (
        f"vehicles {args.vehicles}, speed {args.speed}, port offset {args.port_offset}, zenoh port {port}")


def test_runs_as_a_non_root_user_owning_its_numba_cache(dockerfile):
    keywords = [i.keyword for i in dockerfile]
    user_at = max(n for n, k in enumerate(keywords) if k == "USER")
    user = dockerfile[user_at].arguments
    assert user.split(":")[0] not in ("root", "0"), f"USER {user}"
    assert user_at < keywords.index("ENTRYPOINT"), "USER comes after ENTRYPOINT"
    assert all(i.keyword != "RUN" or "pip install" not in i.arguments for i in dockerfile[user_at:]), (
        "pip install runs after USER, without the rights to install")
    env = {}
    for instruction in dockerfile:
        if instruction.keyword == "ENV":
            env.update(env_assignments(instruction))
    cache = env.get("NUMBA_CACHE_DIR")
    assert cache and cache.startswith("/"), f"NUMBA_CACHE_DIR {cache!r}"
    made_by_user = [i for i in dockerfile[user_at:] if i.keyword == "RUN" and "mkdir" in i.arguments
                    and ("$NUMBA_CACHE_DIR" in i.arguments or cache in i.arguments)]
    assert made_by_user, f"no RUN mkdir of {cache} as {user} (after line {dockerfile[user_at].line})"


# ---- .dockerignore ---------------------------------------------------------------------------
def ignore_rules(text: str) -> list[tuple[bool, re.Pattern]]:
    """(exclude?, regex) per pattern: Go filepath.Match syntax plus `**`, as Docker reads it."""
    rules = []
    for raw in text.splitlines():
        pattern = raw.strip()
        if not pattern or pattern.startswith("#"):
            continue
        exclude = not pattern.startswith("!")
        pattern = pattern.lstrip("!").strip("/")
        regex = ""
        for token in re.findall(r"\*\*/|\*\*|\*|\?|[^*?]+", pattern):
            regex += {"**/": "(?:.*/)?", "**": ".*", "*": "[^/]*", "?": "[^/]"}.get(token, re.escape(token))
        rules.append((exclude, re.compile(regex)))
    return rules


def ignored(path: str, rules) -> bool:
    """Whether `path` (relative to the context) is left out: a rule matching the path or one of
    its parent directories decides, the last such rule wins."""
    parts = path.split("/")
    prefixes = ["/".join(parts[:n]) for n in range(1, len(parts) + 1)]
    verdict = False
    for exclude, regex in rules:
        if any(regex.fullmatch(prefix) for prefix in prefixes):
            verdict = exclude
    return verdict


def test_dockerignore_keeps_git_venvs_and_caches_out():
    rules = ignore_rules(DOCKERIGNORE.read_text())
    for path in (".git/HEAD", ".venv/bin/python", "mavsitl.egg-info/PKG-INFO",
                 "sitl/__pycache__/cli.cpython-311.pyc", "autopilot/estimator/__pycache__/x.nbi",
                 ".pytest_cache/v/cache/nodeids", "flight.jsonl"):
        assert ignored(path, rules), f"{path} would be sent to the build"


def test_dockerignore_sends_everything_pip_install_needs():
    rules = ignore_rules(DOCKERIGNORE.read_text())
    needed = ["pyproject.toml", PYPROJECT["project"]["readme"]]
    for include in PYPROJECT["tool"]["setuptools"]["packages"]["find"]["include"]:
        package = include.rstrip("*")
        needed += [str(p.relative_to(REPO)) for p in (REPO / package).rglob("*")
                   if p.is_file() and "__pycache__" not in p.parts]
    left_out = [path for path in needed if ignored(path, rules)]
    assert len(needed) > 50 and not left_out, f"{len(left_out)} of {len(needed)} needed files left out: {left_out[:10]}"


# ---- compose.yaml ----------------------------------------------------------------------------
VARIABLE = re.compile(r"\$(?:\{(?P<braced>[^}]*)\}|(?P<escaped>\$)|(?P<bare>[A-Za-z_]\w*))")


def substitute(text: str, env: dict[str, str]) -> str:
    """Compose's interpolation of `${VAR:-default}` (unset or empty), `${VAR-default}` (unset),
    `${VAR}`, `$VAR` and `$$`; anything else is refused."""
    def replace(match: re.Match) -> str:
        if match["escaped"]:
            return "$"
        if match["bare"]:
            return env.get(match["bare"], "")
        name, sep, default = re.fullmatch(r"(\w*)(:-|-)?(.*)", match["braced"], re.S).groups()
        if not re.fullmatch(r"[A-Za-z_]\w*", name) or (default and not sep):
            raise ValueError(f"unsupported interpolation ${{{match['braced']}}}")
        value = env.get(name)
        if sep == ":-" and not value or sep == "-" and value is None:
            return default
        return value or ""
    return VARIABLE.sub(replace, text)


@pytest.fixture(scope="module")
def services() -> dict:
    document = yaml.safe_load(COMPOSE.read_text())
    assert isinstance(document, dict) and isinstance(document.get("services"), dict), document
    return document["services"]


def service_argv(service: dict, env: dict[str, str] | None = None) -> list[str]:
    command = service["command"]
    assert isinstance(command, list) and all(isinstance(w, str) for w in command), (
        f"command {command!r} is not a list of strings (exec form)")
    return [substitute(word, env or {}) for word in command]


def zenohd_listen(services: dict) -> str:
    argv = service_argv(services["zenohd"])
    listen = [argv[n + 1] for n, word in enumerate(argv[:-1]) if word in ("-l", "--listen")]
    assert len(listen) == 1, f"zenohd command {argv}: listen endpoints {listen}"
    return listen[0]


def test_substitute_follows_compose_rules():
    env = {"SET": "3", "EMPTY": ""}
    cases = {"${SET:-1}": "3", "${UNSET:-1}": "1", "${EMPTY:-1}": "1", "${EMPTY-1}": "",
             "${UNSET-1}": "1", "${SET}": "3", "$SET": "3", "$$SET": "$SET", "${UNSET}": ""}
    got = {text: substitute(text, env) for text in cases}
    assert got == cases, got
    with pytest.raises(ValueError, match="unsupported"):
        substitute("${SET:?needed}", env)


def test_compose_has_the_router_the_stack_and_the_tools(services):
    assert set(services) == {"zenohd", "stack", "monitor", "recorder"}, sorted(services)


def test_every_service_uses_host_networking(services):
    modes = {name: service.get("network_mode") for name, service in services.items()}
    assert all(mode == "host" for mode in modes.values()), modes


def test_zenohd_image_is_the_installed_zenoh_release(services):
    image = services["zenohd"]["image"]
    match = re.fullmatch(r"eclipse/zenoh:(\d+)\.(\d+)\.(\d+)", image)
    assert match, f"zenohd image {image!r}, expected eclipse/zenoh pinned to X.Y.Z"
    installed = importlib.metadata.version("eclipse-zenoh")
    assert match.groups()[:2] == tuple(installed.split(".")[:2]), (
        f"router image {image}, eclipse-zenoh {installed} installed: major.minor differ")


def test_zenohd_listens_on_loopback_only(services):
    argv = service_argv(services["zenohd"])
    host, port = parse_tcp_endpoint(zenohd_listen(services))
    assert (host, port) == (LOOPBACK, 7447), f"zenohd listens on {host}:{port}"
    assert "--no-multicast-scouting" in argv, f"zenohd command {argv}: multicast scouting left on"
    assert not any(word.startswith("--rest-http-port") for word in argv), f"REST plugin enabled: {argv}"


@pytest.mark.parametrize("name", sorted(SITL_SERVICES))
def test_sitl_service_runs_the_image_built_from_the_dockerfile(services, name):
    service = services[name]
    build = service["build"]
    context = (COMPOSE.parent / build["context"]).resolve()
    assert context == REPO, f"{name}: build context {context}, expected {REPO}"
    assert (context / build["dockerfile"]).resolve() == DOCKERFILE, f"{name}: dockerfile {build['dockerfile']}"
    assert service["image"] == services["stack"]["image"], (name, service["image"])


@pytest.mark.parametrize("name", sorted(SITL_SERVICES))
def test_sitl_service_command_parses_and_joins_zenohd(services, name):
    args = parse_sitl(service_argv(services[name]))
    assert args.command == SITL_SERVICES[name], f"{name} runs `sitl {args.command}`"
    assert args.zenoh_connect == zenohd_listen(services), (
        f"{name} joins {args.zenoh_connect}, zenohd listens on {zenohd_listen(services)}")


def test_stack_defaults_and_overrides_are_a_valid_stack(services):
    defaults = parse_sitl(service_argv(services["stack"]))
    stack_config(defaults, defaults.vehicles, defaults.zenoh_listen).validate()
    assert (defaults.airframe, defaults.vehicles, defaults.speed, defaults.port_offset) == ("quad_x", 1, 1.0, 0), (
        f"defaults: {defaults.airframe}, {defaults.vehicles} vehicles, speed {defaults.speed}, "
        f"port offset {defaults.port_offset}")
    overridden = parse_sitl(service_argv(services["stack"], {"VEHICLES": "3", "SPEED": "0", "AIRFRAME": "hex_x"}))
    stack_config(overridden, overridden.vehicles, overridden.zenoh_listen).validate()
    assert (overridden.airframe, overridden.vehicles, overridden.speed) == ("hex_x", 3, 0.0), (
        overridden.airframe, overridden.vehicles, overridden.speed)
    assert services["stack"]["depends_on"] == ["zenohd"], services["stack"]["depends_on"]


def test_monitor_and_recorder_are_tools_started_on_demand(services):
    for name in ("monitor", "recorder"):
        assert services[name].get("profiles") == ["tools"], f"{name}: profiles {services[name].get('profiles')}"
        assert services[name]["depends_on"] == ["zenohd"], f"{name}: depends_on {services[name]['depends_on']}"
    assert services["monitor"].get("tty") is True, "the monitor's table needs a terminal"


def test_recorder_writes_into_its_volume(services):
    args = parse_sitl(service_argv(services["recorder"]))
    targets = [volume.split(":")[1] for volume in services["recorder"]["volumes"]]
    assert str(PurePosixPath(args.out).parent) in targets, f"--out {args.out}, volumes mounted at {targets}"
