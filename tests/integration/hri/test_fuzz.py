"""The REST API fuzzed from its own OpenAPI spec (schemathesis, bounded examples): no request gets a 5xx."""
import hypothesis
import pytest

schemathesis = pytest.importorskip("schemathesis")
from schemathesis import runner  # noqa: E402
from schemathesis.checks import not_a_server_error  # noqa: E402
from schemathesis.runner import events  # noqa: E402

EXAMPLES_PER_OPERATION = 25
# the fuzzer sends wrong logins: keep the rate limit (tested in test_server.py) from locking the next role out
HRI_PARAMS = {"login_max_failures": 1000, "login_peer_max_failures": 100000}


@pytest.mark.filterwarnings("ignore::DeprecationWarning")   # schemathesis 3.37 on jsonschema 4.2x
@pytest.mark.parametrize("role", ["admin", "operator", None])
def test_rest_api_fuzz_has_no_server_error(shared_hri, role):
    headers = {"Authorization": f"Bearer {shared_hri.login(role)}"} if role else {}
    schemathesis.experimental.OPEN_API_3_1.enable()   # FastAPI writes OpenAPI 3.1
    schema = schemathesis.from_uri(f"{shared_hri.url}/openapi.json", base_url=shared_hri.url)
    settings = hypothesis.settings(max_examples=EXAMPLES_PER_OPERATION if role == "admin" else 8, deadline=None,
                                   database=None, derandomize=True,
                                   suppress_health_check=list(hypothesis.HealthCheck))
    failures, checked = [], 0
    for event in runner.from_schema(schema, checks=[not_a_server_error], hypothesis_settings=settings,
                                    headers=headers, request_timeout=10000).execute():
        if isinstance(event, events.AfterExecution):
            checked += 1
            result = event.result
            if result.has_failures or result.has_errors:   # a 5xx, or an error of the run itself
                failures.append(f"{event.method} {event.path}: {event.status.name} "
                                f"{[(c.message, c.example.body) for c in result.checks if c.value.name != 'success']}"
                                f" {[e.exception for e in result.errors]}")
    assert checked >= 13, f"only {checked} operations fuzzed"
    assert not failures, "\n".join(failures)
