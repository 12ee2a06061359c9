puppetsearch_module(eval ps_app)
