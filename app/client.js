// hybridpm's page script (added to viser's page by app/viser_hooks.py, allowed by hash).
(() => {})();
