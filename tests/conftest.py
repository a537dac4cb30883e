"""pytest options of the suite: ``--long`` runs the property-based tests with thousands of
generated examples instead of CI's few dozen."""


def pytest_addoption(parser):
    parser.addoption("--long", action="store_true", default=False,
                     help="property-based tests with thousands of examples per target (slow)")
