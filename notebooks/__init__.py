"""The notebooks: a package only so that pytest names their conftest apart from the tests'."""
