"""Built-in plugin folders (the repository's states/, tasks/, robots/), mapped here by pyproject."""
