# Owned by the service work (issue 4): the granary CLI.
